"""Plumbing: seeded generators, atomic pickle-free files, thread caps, tables."""

import json

import numpy as np
import pandas as pd
import pytest
from threadpoolctl import threadpool_info

from psrcore.utils import (
    atomic_path,
    limit_blas_threads,
    load_npz,
    make_rng,
    save_json,
    save_npz,
    write_table,
)


def test_make_rng_is_deterministic_and_keyed():
    assert make_rng(3, 1).random() == make_rng(3, 1).random()
    assert make_rng(3, 1).random() != make_rng(3, 2).random()
    assert make_rng(3).random() != make_rng(4).random()


@pytest.mark.parametrize(
    ("args", "error", "match"),
    [
        ((-1,), ValueError, "seed=-1 must be >= 0"),
        ((1.5,), TypeError, "seed=1.5 must be an integer"),
        ((1, -2), ValueError, r"keys\[0\]=-2 must be >= 0"),
        ((True,), TypeError, "seed=True"),
    ],
)
def test_make_rng_bad_seed(args, error, match):
    with pytest.raises(error, match=match):
        make_rng(*args)


def test_atomic_path_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.csv"
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []


def test_atomic_path_replaces_on_success(tmp_path):
    target = tmp_path / "sub" / "out.png"
    with atomic_path(target) as tmp:
        assert tmp.suffix == ".png" and tmp.parent == target.parent
        tmp.write_text("done")
    assert target.read_text() == "done"
    assert [p.name for p in target.parent.iterdir()] == ["out.png"]


@pytest.mark.parametrize("umask", [0o022, 0o002])
def test_outputs_get_the_permissions_of_the_umask(tmp_path, umask):
    import os

    previous = os.umask(umask)
    try:
        (tmp_path / "plain.txt").write_text("x")  # what open(path, "w") gives: the truth
        write_table(pd.DataFrame({"a": [1]}), tmp_path / "t.csv", tmp_path / "t.md")
        save_npz(tmp_path / "a.npz", {"a": np.arange(3)})
        with atomic_path(tmp_path / "figure.png") as tmp:
            tmp.unlink()  # a writer that replaces the file (matplotlib, pandas)
            tmp.write_bytes(b"png")
    finally:
        os.umask(previous)
    modes = {p.name: p.stat().st_mode & 0o777 for p in tmp_path.iterdir()}
    assert modes.pop("plain.txt") == 0o666 & ~umask
    written = ["t.csv", "t.md", "a.npz", "a.json", "figure.png"]
    assert modes == dict.fromkeys(written, 0o666 & ~umask)


def test_npz_round_trip_with_sidecar(tmp_path):
    path = tmp_path / "model.npz"
    arrays = {"B_ao": np.arange(12.0).reshape(3, 4), "labels": np.array([1, 2, 3])}
    save_npz(path, arrays, metadata={"seed": 7})
    loaded, sidecar = load_npz(path)
    for name, value in arrays.items():
        np.testing.assert_array_equal(loaded[name], value)
    assert sidecar["metadata"] == {"seed": 7}
    assert sidecar["arrays"] == ["B_ao", "labels"]
    assert "numpy" in sidecar["versions"]


def test_npz_refuses_object_arrays_and_bad_suffix(tmp_path):
    with pytest.raises(TypeError, match="needs pickle"):
        save_npz(tmp_path / "x.npz", {"bad": np.array([{"a": 1}], dtype=object)})
    with pytest.raises(ValueError, match="must end in '.npz'"):
        save_npz(tmp_path / "x.npy", {"a": np.zeros(2)})
    assert list(tmp_path.iterdir()) == []


def test_save_json(tmp_path):
    save_json(tmp_path / "a.json", {"b": 1, "a": [1, 2]})
    assert json.loads((tmp_path / "a.json").read_text()) == {"a": [1, 2], "b": 1}


def test_write_table_csv_and_markdown(tmp_path):
    frame = pd.DataFrame({"planner": ["greedy_mi", "random"], "value": [0.5, 1.0 / 3.0]})
    write_table(frame, tmp_path / "t.csv", tmp_path / "t.md")
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "t.csv"), frame, atol=1e-6)
    markdown = (tmp_path / "t.md").read_text().splitlines()
    assert markdown[0].startswith("| planner") and "0.333333" in markdown[3]
    with pytest.raises(TypeError, match="pandas.DataFrame"):
        write_table([1, 2], tmp_path / "u.csv")


def test_limit_blas_threads_caps_pools():
    with limit_blas_threads(1):
        assert all(pool["num_threads"] == 1 for pool in threadpool_info())
    with pytest.raises(ValueError, match="threads=0 must be >= 1"):
        limit_blas_threads(0)
    with pytest.raises(TypeError, match="threads='2'"):
        limit_blas_threads("2")


class _Diverged(RuntimeError):
    pass


def test_retry_moves_to_the_next_seed_until_a_run_succeeds():
    from psrcore.utils.retry import SEED_STRIDE, first_successful_seed

    tried = []

    def simulate(seed):
        tried.append(seed)
        if len(tried) < 3:
            raise _Diverged(f"seed={seed}")
        return "data"

    assert first_successful_seed(simulate, 7, _Diverged) == ("data", 7 + 2 * SEED_STRIDE, 2)
    assert tried == [7, 7 + SEED_STRIDE, 7 + 2 * SEED_STRIDE]


def test_retry_gives_up_after_the_attempts_and_lets_other_errors_through():
    from psrcore.utils.retry import first_successful_seed

    def diverge(seed):
        raise _Diverged(f"seed={seed}")

    with pytest.raises(_Diverged, match="all 2 attempts from seed 5"):
        first_successful_seed(diverge, 5, _Diverged, attempts=2)

    def broken(seed):
        raise KeyError("not a divergence")

    with pytest.raises(KeyError):
        first_successful_seed(broken, 5, _Diverged)


def test_group_intervals_by_hand():
    import pandas as pd

    from psrcore.utils.stats import group_intervals

    rows = pd.DataFrame({"k": ["a", "a", "a", "b"], "j": 1, "value": [1.0, 2.0, 3.0, 5.0]})
    table = group_intervals(rows, ["k", "j"])
    assert table.columns.tolist() == ["k", "j", "n", "mean", "ci95_low", "ci95_high"]
    half = 4.302653 / np.sqrt(3)  # t(0.975, 2) * sem of (1, 2, 3)
    np.testing.assert_allclose(
        table.iloc[0, 2:].astype(float), [3, 2, 2 - half, 2 + half], rtol=1e-6
    )
    # one value: no interval, not a zero-width one
    np.testing.assert_allclose(table.iloc[1, 2:].astype(float), [1, 5, np.nan, np.nan])


def test_mean_interval_of_a_count_stays_in_its_range():
    from psrcore.utils.stats import mean_interval

    # pushes per goal of 2 seeds, 1 and 20 (the t interval is 10.5 +- 120.7)
    low, high = mean_interval([1.0, 20.0])
    np.testing.assert_allclose([low, high], 10.5 + np.array([-1, 1]) * 12.706205 * 9.5)
    assert mean_interval([1.0, 20.0], bounds=(0, 20)) == (0.0, 20.0)
    assert mean_interval([10.0, 11.0, 12.0], bounds=(0, None)) == mean_interval([10, 11, 12])
    assert mean_interval([4.0, 4.0, 4.0], bounds=(0, 10)) == (4.0, 4.0)  # no spread


def test_wilson_interval_matches_the_formula_and_refuses_fractions():
    from psrcore.utils.stats import wilson_interval

    z = 1.959964  # Wilson (1927) by hand, 3 successes of 5
    n, p = 5, 0.6
    centre = (p + z**2 / (2 * n)) / (1 + z**2 / n)
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / (1 + z**2 / n)
    np.testing.assert_allclose(wilson_interval(3, 5), [centre - half, centre + half], rtol=1e-6)
    assert wilson_interval(0, 1)[0] == 0.0 and np.isnan(wilson_interval(0, 0)).all()
    with pytest.raises(ValueError, match="successes=2.5 must be an integer"):
        wilson_interval(2.5, 5)


def test_group_intervals_proportion_is_wilson():
    import pandas as pd

    from psrcore.utils.stats import group_intervals

    # 1 success of 4: Wilson 95% interval by hand (z = 1.959964)
    rows = pd.DataFrame({"k": "a", "value": [1, 0, 0, 0]})
    z, n, p = 1.959964, 4, 0.25
    centre = (p + z**2 / (2 * n)) / (1 + z**2 / n)
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / (1 + z**2 / n)
    table = group_intervals(rows, ["k"], proportion=True)
    np.testing.assert_allclose(
        table.iloc[0, 1:].astype(float), [4, 0.25, centre - half, centre + half], rtol=1e-6
    )
    assert table["ci95_low"].iloc[0] > 0  # never below 0, unlike a t interval


def test_a_command_line_takes_its_flags_from_the_keywords():
    from psrcore.utils.cli import call_from_command_line

    def run(output, *, n_objects=10, noise=0.5, cores=(1, 2), steps: tuple[float, ...] = (),
            point: dict | None = None, tmpdir=None, plot=False):  # fmt: skip
        return {"output": output, "n_objects": n_objects, "noise": noise, "cores": cores,
                "steps": steps, "point": point, "tmpdir": tmpdir, "plot": plot}  # fmt: skip

    argv = ["--output", "o.json", "--n-objects", "3", "--cores", "2", "4", "--steps", "0.5",
            "1", "--point", '{"seed": 1}', "--tmpdir", "/x", "--plot", "true"]  # fmt: skip
    assert call_from_command_line(run, argv) == {
        "output": "o.json", "n_objects": 3, "noise": 0.5, "cores": [2, 4], "steps": [0.5, 1.0],
        "point": {"seed": 1}, "tmpdir": "/x", "plot": True,
    }  # fmt: skip
    assert call_from_command_line(run, ["--output", "o"])["cores"] == (1, 2)  # the default
    with pytest.raises(SystemExit):
        call_from_command_line(run, ["--n-objects", "3"])  # --output is required
