"""The README is a guide a clone can follow: short, its links and commands exist."""

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
README = (REPO / "README.md").read_text()


def test_the_readme_is_a_short_guide():
    assert len(README.splitlines()) <= 200
    assert "../shared" not in README  # a clone has no ../shared


def test_every_local_path_the_readme_names_exists():
    linked = re.findall(r"\]\(([^)#]+)\)", README)
    named = re.findall(r"`((?:config|workflow|psrcore|envs_drake|benchmarks|tests|docs)/[^`*<]+)`",
                       README)  # fmt: skip
    paths = [p.split()[0].rstrip("/") for p in [*linked, *named] if "://" not in p]
    assert paths and [p for p in paths if not (REPO / p).exists()] == []


def test_every_make_target_the_readme_names_is_in_the_makefile():
    targets = set(re.findall(r"^([a-z-]+):", (REPO / "Makefile").read_text(), re.MULTILINE))
    named = set(re.findall(r"`make ([a-z-]+)", README)) | set(
        re.findall(r"^make ([a-z-]+)", README, re.MULTILINE)
    )
    assert named and named <= targets, named - targets
