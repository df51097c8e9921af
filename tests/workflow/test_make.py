"""The Makefile's targets: help lists them, clean removes every output, test-fast's selection."""

import re
import shutil
import subprocess

import pytest
from tiny_workflow import REPO

PHONY = re.search(r"^\.PHONY: (.+)$", (REPO / "Makefile").read_text(), re.M).group(1).split()


def _make(folder, *args):
    return subprocess.run(
        ["make", "-C", str(folder), *args], capture_output=True, text=True, timeout=60
    )


@pytest.fixture
def checkout(tmp_path):
    """The Makefile in an empty folder (no .venv: targets that need none must not build one)."""
    shutil.copy(REPO / "Makefile", tmp_path)
    return tmp_path


def test_help_lists_every_target(checkout):
    for call in ([], ["help"]):  # help is the default goal
        result = _make(checkout, *call)
        assert result.returncode == 0, result.stderr
        listed = re.findall(r"^  make (\S+) ", result.stdout, re.M)
        assert listed == PHONY
    assert not (checkout / ".venv").exists()


def test_clean_removes_every_output_but_the_readme(checkout):
    outputs = [
        "results/inhand/data/train~0.npz",
        "results/wam/method~nn/seed~0/params.json",
        "results/srl/data~inhand/seed~0/scores.csv",
        "results/tables/runs.csv",
        "results/report.html",
        "results/.inhand.tmp.csv",
    ]
    for name in [*outputs, "results/README.md"]:
        (checkout / name).parent.mkdir(parents=True, exist_ok=True)
        (checkout / name).write_text("x")
    result = _make(checkout, "clean")
    assert result.returncode == 0, result.stderr
    assert [p.name for p in (checkout / "results").iterdir()] == ["README.md"]


def test_test_fast_deselects_every_heavy_marker():
    """Markers are honest: tests/conftest.py refuses a tiny_run test without them."""
    fast = re.search(r"^FAST := (.+)$", (REPO / "Makefile").read_text(), re.M).group(1)
    heavy = re.findall(r'^    "(\w+): ', (REPO / "pyproject.toml").read_text(), re.M)
    assert sorted(heavy) == ["cluster", "drake", "lab", "notebooks", "slurm", "workflow"]
    assert fast == " and ".join(f"not {marker}" for marker in heavy)
