"""Shared fixtures: the tiny-config workflow runs once per test session."""

import pytest
from tiny_workflow import TINY, make_workdir, run_snakemake


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory):
    """Working directory of one ``snakemake --cores 2`` run of the tiny config (every target)."""
    workdir = make_workdir(tmp_path_factory.mktemp("wf") / "run", TINY)
    result = run_snakemake(workdir, "--cores", "2")
    assert result.returncode == 0, result.stderr[-3000:]
    return workdir


def pytest_collection_modifyitems(config, items):
    """Keep `make test-fast` honest: a test on the tiny run carries its heavy markers."""
    for item in items:
        markers = {marker.name for marker in item.iter_markers()}
        if "tiny_run" in item.fixturenames and not {"workflow", "drake"} <= markers:
            raise pytest.UsageError(f"{item.nodeid} uses tiny_run: mark it workflow and drake")
