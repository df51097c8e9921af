"""Benchmark of the low-rank HSE-PSR at paper 001 scale (T = 30,000 frames, rank 1000).

Synthetic motor babbling: a planar 7-link arm whose joints track piecewise
constant random targets (the 7-dim actions) with a first-order lag, rendered
as a 64 x 48 "depth" image (3,072-dim float32 observations, sensor noise).
In one run, capped to ``--threads`` BLAS threads:

* low-rank fit at T = 30,000 (target <= 120 s) and the process's peak RSS
  (target <= 6 GiB);
* filter update + prediction (steps/s, target >= 30) at T = 30,000 and at a
  smaller T, to show that the per-step cost does not grow with T, for
  ``mode="expected"`` and ``mode="map"`` (MAP scores every training frame);
* the dense exact reference (:mod:`psrcore._reference.dense_hsepsr`) at T = 2,000
  (fit, steps/s) and its agreement with the low-rank model on the same data;
* batched evaluation at T = 30,000 (target >= 1000 steps/s): ``--starts`` start points
  of ``--batch-steps`` steps each, filtered and predicted in both modes (one prior per
  step for both) by ``filter_predictors_many`` on one BLAS thread and on ``--threads``,
  beside the per-start loop of ``filter_predictors`` (the arm experiment's code path
  before batching) on the same start points, and their largest differences.

The summary (``seconds``, ``target_seconds``, ``meets_target``) is the low-rank fit's.

Usage: ``run(output, frames=..., ...)``, or
python benchmarks/bench_hsepsr.py --output results/bench/hsepsr.json
"""

import os
import resource
import sys
import time
import tracemalloc

import numpy as np

from psrcore._reference.dense_hsepsr import DenseHSEPSR
from psrcore.data import Trajectory
from psrcore.hsepsr import HSEPSR
from psrcore.utils import limit_blas_threads, make_rng, save_json
from psrcore.utils.cli import call_from_command_line

WIDTH, HEIGHT = 64, 48


def _render(angles, rng, chunk=500):
    """Depth-like image of a planar 7-link arm: Gaussian blobs at the joints and tip."""
    ys, xs = np.mgrid[0:HEIGHT, 0:WIDTH]
    pixels = np.stack([xs.ravel(), ys.ravel()], axis=1).astype(np.float32)  # (3072, 2)
    pixel_norms = (pixels**2).sum(axis=1)
    link = 5.0
    images = np.empty((len(angles), WIDTH * HEIGHT), dtype=np.float32)
    for start in range(0, len(angles), chunk):
        cumulative = np.cumsum(angles[start : start + chunk], axis=1)
        steps = link * np.stack([np.cos(cumulative), np.sin(cumulative)], axis=2)
        joints = (np.array([WIDTH / 2, 4.0]) + np.cumsum(steps, axis=1)).astype(np.float32)
        # ||pixel - joint||^2 for every frame, joint and pixel: (n, 7, 3072)
        squared = (joints**2).sum(-1)[..., None] + pixel_norms - 2.0 * joints @ pixels.T
        image = np.exp(squared * np.float32(-1.0 / 18.0)).sum(axis=1)
        image += rng.standard_normal(image.shape, dtype=np.float32) * np.float32(0.02)
        images[start : start + chunk] = image
    return images


def babbling(n_steps, seed):
    """Motor babbling: targets held 10-60 frames, joints follow with a lag."""
    rng = make_rng(seed)
    holds = rng.integers(10, 60, size=n_steps // 10 + 1)
    targets = rng.uniform(-0.8, 0.8, size=(len(holds), 7)) + np.array([1.4] + [0.0] * 6)
    actions = np.repeat(targets, holds, axis=0)[:n_steps]
    angles = np.empty_like(actions)
    q = actions[0].copy()
    gain = 0.15 * (1.0 + 0.2 * np.sin(np.arange(7)))  # joints with different speeds
    for t in range(n_steps):
        q = q + gain * (actions[t] - q) + rng.normal(0, 0.005, 7)
        angles[t] = q
    return Trajectory(actions, _render(angles, rng))


def _peak_rss_gib():
    scale = 1024**2 if sys.platform != "darwin" else 1024**3  # KiB on Linux
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / scale


def _steps_per_second(model, test, n_steps, mode):
    """Public-API filter loop: predict(s, a_t) then update(s, a_t, o_t).

    Returns wall-clock steps/s, CPU seconds per step (all threads) and the
    predictions. On shared cores the CPU time is the robust figure.
    """
    state = model.initial_state()
    predictions = np.empty((n_steps, test.observations.shape[1]))
    start, cpu = time.perf_counter(), time.process_time()
    for t in range(n_steps):
        action, observation = test.actions[t], test.observations[t]
        predictions[t] = model.predict(state, action, mode=mode)
        state = model.update(state, action, observation)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    return {"steps_per_s": n_steps / wall, "cpu_ms_per_step": 1e3 * cpu / n_steps}, predictions


def _fit_timed(model, trajectory):
    """Wall-clock and CPU (all threads) seconds of ``model.fit``."""
    start, cpu = time.perf_counter(), time.process_time()
    model.fit(trajectory)
    return time.perf_counter() - start, time.process_time() - cpu


def _fit_traced(model, trajectory):
    """Fit seconds and the peak of memory allocated during the fit (tracemalloc), GiB."""
    tracemalloc.start()
    seconds, cpu = _fit_timed(model, trajectory)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return seconds, cpu, peak / 1024**3


def bench_low_rank(n_frames, rank, test, n_steps, seed):
    train = babbling(n_frames, seed)
    model = HSEPSR(rank=rank, random_state=0)
    fit_seconds, fit_cpu = _fit_timed(model, train)
    del train
    result = {"n_frames": n_frames, "rank": rank, "fit_s": fit_seconds, "fit_cpu_s": fit_cpu}
    result["factor_ranks"] = model.factor_ranks_
    result["clusters"] = model.rank_
    for mode in ("expected", "map"):
        speed, predictions = _steps_per_second(model, test, n_steps, mode)
        error = float(np.mean((predictions - test.observations[:n_steps]) ** 2))
        result[mode] = {**speed, "mse": error}
    return result, model


BOTH_MODES = {"expected": {"mode": "expected"}, "map": {"mode": "map"}}


def _start_pieces(test, n_starts, n_steps, seed):
    """``n_starts`` seeded windows of ``n_steps`` steps of ``test`` (the start points)."""
    offsets = np.sort(make_rng(seed).choice(len(test) - n_steps + 1, n_starts, replace=False))
    return [
        Trajectory(test.actions[o : o + n_steps], test.observations[o : o + n_steps])
        for o in offsets
    ]


def _timed(function):
    start, cpu = time.perf_counter(), time.process_time()
    result = function()
    return result, time.perf_counter() - start, time.process_time() - cpu


def bench_batched(model, pieces, threads):
    """Filter + predict in both modes: batched over start points vs the per-start loop.

    The batched form runs on one BLAS thread (as a one-thread Snakemake job runs it) and
    on ``threads``; the per-start loop pins one thread itself (``psrcore.hsepsr``).
    """
    n_steps = sum(len(piece) for piece in pieces)
    with limit_blas_threads(1):
        (batched, batched_ends), wall, cpu = _timed(
            lambda: model.filter_predictors_many(pieces, BOTH_MODES)
        )
    _, threaded_wall, threaded_cpu = _timed(
        lambda: model.filter_predictors_many(pieces, BOTH_MODES)
    )
    loop, loop_wall, loop_cpu = _timed(
        lambda: [model.filter_predictors(piece, BOTH_MODES) for piece in pieces]
    )
    result = {"n_starts": len(pieces), "steps": n_steps, "threads": threads}
    for name, seconds, cpu_s in (
        ("batched", wall, cpu),
        ("batched_threads", threaded_wall, threaded_cpu),
        ("loop", loop_wall, loop_cpu),
    ):
        result[name] = {"steps_per_s": n_steps / seconds, "cpu_ms_per_step": 1e3 * cpu_s / n_steps}
    result["speedup"] = loop_wall / wall
    result["speedup_threads"] = loop_wall / threaded_wall
    expected = np.concatenate(batched["expected"]) - np.concatenate(
        [p["expected"] for p, _ in loop]
    )
    same_map = np.concatenate(batched["map"]) == np.concatenate([p["map"] for p, _ in loop])
    result["max_abs_difference"] = {
        "state": float(np.abs(batched_ends - np.array([end for _, end in loop])).max()),
        "expected_m": float(np.abs(expected).max()),
    }
    result["map_frames_equal_fraction"] = float(same_map.all(axis=1).mean())
    result["load_average_1min"] = os.getloadavg()[0]
    return result


def bench_dense(n_frames, rank, test, n_steps, seed):
    """Dense exact reference vs the low-rank model on the same T = n_frames data."""
    train = babbling(n_frames, seed)
    dense = DenseHSEPSR()
    dense_fit, dense_cpu, dense_memory = _fit_traced(dense, train)
    low_rank = HSEPSR(rank=rank, random_state=0)
    low_rank_fit, low_rank_cpu, low_rank_memory = _fit_traced(low_rank, train)
    result = {
        "n_frames": n_frames,
        "dense_fit_s": dense_fit,
        "dense_fit_cpu_s": dense_cpu,
        "dense_fit_peak_traced_gib": dense_memory,
        "low_rank_fit_s": low_rank_fit,
        "low_rank_fit_cpu_s": low_rank_cpu,
        "low_rank_fit_peak_traced_gib": low_rank_memory,
        "low_rank_clusters": low_rank.rank_,
    }
    truth = test.observations[:n_steps]
    for mode in ("expected", "map"):
        dense_speed, dense_pred = _steps_per_second(dense, test, n_steps, mode)
        low_speed, low_pred = _steps_per_second(low_rank, test, n_steps, mode)
        result[mode] = {
            "dense": dense_speed,
            "low_rank": low_speed,
            "dense_mse": float(np.mean((dense_pred - truth) ** 2)),
            "low_rank_mse": float(np.mean((low_pred - truth) ** 2)),
            # ||P_low - P_dense||_F / ||P_dense - mean frame||_F
            "relative_difference": float(
                np.linalg.norm(low_pred - dense_pred)
                / np.linalg.norm(dense_pred - truth.mean(axis=0))
            ),
        }
    return result


def run(
    output,
    *,
    frames=30000,
    small_frames=5000,
    dense_frames=2000,
    rank=1000,
    steps=300,
    dense_steps=30,
    starts=100,
    batch_steps=20,
    threads=2,
):
    """Time the low-rank fit, filtering and batched evaluation, beside the dense reference;
    write the JSON to ``output``.

    Parameters
    ----------
    output : str or Path
        JSON file to write.
    frames : int
        Training frames of the timed low-rank fit.
    small_frames : int
        Training frames of the second, smaller low-rank fit (the per-step cost against T).
    dense_frames : int
        Training frames of the dense reference and the low-rank model beside it.
    rank : int
        Rank of the low-rank models.
    steps : int
        Filter steps timed per low-rank model and mode.
    dense_steps : int
        Filter steps timed per model and mode beside the dense reference.
    starts : int
        Start points of the batched evaluation.
    batch_steps : int
        Steps per start point.
    threads : int
        BLAS threads.

    Returns
    -------
    dict
        What was written: the summary, ``low_rank``, ``low_rank_small_T``,
        ``dense_reference``, ``batched``, ``targets`` and ``meets_targets``.
    """
    test = babbling(max(steps, dense_steps, 2 * starts * batch_steps), seed=99)
    pieces = _start_pieces(test, starts, batch_steps, seed=0)
    with limit_blas_threads(threads):
        large, model = bench_low_rank(frames, rank, test, steps, seed=1)
        large["peak_rss_gib"] = _peak_rss_gib()
        batched = bench_batched(model, pieces, threads)
        del model
        small, _ = bench_low_rank(small_frames, rank, test, steps, seed=2)
        dense = bench_dense(dense_frames, rank, test, dense_steps, seed=3)
    result = {
        "seconds": large["fit_s"],
        "target_seconds": 120.0,
        "meets_target": large["fit_s"] <= 120.0,
        "benchmark": "hsepsr",
        "threads": threads,
        "observation_shape": [HEIGHT, WIDTH],
        "action_dim": 7,
        "low_rank": large,
        "low_rank_small_T": small,
        "dense_reference": dense,
        "batched": batched,
        "targets": {
            "fit_s": 120.0,
            "peak_rss_gib": 6.0,
            "steps_per_s": 30.0,
            "batched_steps_per_s": 1000.0,
        },
        "meets_targets": {
            "fit": large["fit_s"] <= 120.0,
            "memory": large["peak_rss_gib"] <= 6.0,
            "real_time_expected": large["expected"]["steps_per_s"] >= 30.0,
            "real_time_map": large["map"]["steps_per_s"] >= 30.0,
            "batched_both_modes": batched["batched"]["steps_per_s"] >= 1000.0,
            "batched_both_modes_threads": batched["batched_threads"]["steps_per_s"] >= 1000.0,
        },
        "load_average_1min_at_end": os.getloadavg()[0],
    }
    save_json(output, result)
    print(result)
    return result


def main(argv=None):
    """The command line: each option of :func:`run` as a flag (left out: its default)."""
    call_from_command_line(run, argv, __doc__.splitlines()[0])


if __name__ == "__main__":
    main()
