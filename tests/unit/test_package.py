"""psrcore as a library: its public names, and an install without the pipeline or Drake."""

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import psrcore

REPO = Path(__file__).resolve().parents[2]


def test_every_public_name_resolves_to_its_module():
    for name in psrcore.__all__:
        value = getattr(psrcore, name)
        if name != "__version__":
            assert value.__module__.startswith("psrcore."), name
    assert psrcore.TPSR is __import__("psrcore.tpsr").tpsr.TPSR
    assert set(psrcore.__all__) <= set(dir(psrcore))
    with pytest.raises(AttributeError, match="has no attribute 'TSPR'"):
        psrcore.TSPR  # noqa: B018


def test_fitting_and_filtering_needs_neither_snakemake_nor_drake():
    script = """
import sys
import numpy as np
import psrcore
rng = np.random.default_rng(0)
episodes = [psrcore.Trajectory(rng.integers(2, size=40), rng.normal(size=(40, 3)))
            for _ in range(10)]
tpsr = psrcore.TPSR(rank=3, features="rbf", n_centers=30, window=2).fit(episodes)
state = tpsr.update(tpsr.initial_state(), episodes[0].actions[0], episodes[0].observations[0])
assert np.all(np.isfinite(state))
print(sorted({"snakemake", "pydrake", "yaml"} & set(sys.modules)))
"""
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, cwd=REPO
    )
    assert done.stdout.strip() == "[]"


@pytest.mark.notebooks
def test_the_quickstart_notebook_runs_without_results(tmp_path):
    """It makes its own data, fits, filters, predicts and reads a POMDP file; its cells assert
    that each model beats the memoryless baseline."""
    import nbformat
    from nbclient import NotebookClient

    notebook = nbformat.read(REPO / "workflow" / "notebooks" / "quickstart.ipynb", as_version=4)
    NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": tmp_path}}
    ).execute()  # raises CellExecutionError on the first failing cell
    printed = "".join(o.get("text", "") for c in notebook.cells for o in c.get("outputs", []))
    assert "TPSR one-step test MSE" in printed and "IO-HMM" in printed


def test_the_library_install_leaves_the_pipeline_and_drake_to_extras():
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    core = {dep.split(">")[0].split("=")[0].strip() for dep in project["dependencies"]}
    assert not core & {"snakemake", "drake", "jupyterlab", "pyyaml", "pyarrow"}
    extras = project["optional-dependencies"]
    assert any(dep.startswith("snakemake") for dep in extras["workflow"])
    assert any(dep.startswith("drake") for dep in extras["sim"])
