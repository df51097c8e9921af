"""Benchmarks of the TPSR library (paper 000 scale: 1312 windows, 342 centres, m = 5).

Each vectorised piece runs beside a plain reference in the same process:

* string-kernel feature matrix, 1312 length-10 strings x 342 centres (target <= 2 s),
  against the per-pair Lodhi recursion (timed on a sample of pairs, scaled to all);
* TPSR fit on 1312 windows (target <= 5 s), against the same fit whose
  accumulations of eqs. 5 and 14 loop over windows;
* one filter update, eqs. 15-16 (target <= 0.2 ms), against a loop over the
  observation kernel centres.

The summary (``seconds``, ``target_seconds``, ``meets_target``) is the fit's.

Usage: ``run(output, windows=..., ...)``, or
python benchmarks/bench_tpsr.py --output results/bench/tpsr.json
"""

import math
import time

import numpy as np

from psrcore.data import Trajectory
from psrcore.features.string_kernel import StringKernelFeatures, _gap_weighted_kernel_pair
from psrcore.tpsr import TPSR
from psrcore.utils import limit_blas_threads, save_json
from psrcore.utils.cli import call_from_command_line


def _median_seconds(function, repeats):
    seconds = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        seconds.append(time.perf_counter() - start)
    return float(np.median(seconds))


def bench_string_kernel(rng, n_windows, n_centers, length, subsequence_length, sample_pairs):
    strings = rng.integers(18, size=(n_windows, length))
    centers = strings[rng.choice(n_windows, n_centers, replace=False)]
    features = StringKernelFeatures(decay=0.5, subsequence_length=subsequence_length).fit(centers)
    fast = _median_seconds(lambda: features.transform(strings), 3)
    pairs = rng.integers(0, [n_windows, n_centers], size=(sample_pairs, 2))
    start = time.perf_counter()
    for i, j in pairs:
        _gap_weighted_kernel_pair(strings[i], centers[j], 0.5, subsequence_length)
    per_pair = (time.perf_counter() - start) / sample_pairs
    # the reference needs every pair plus the self-kernels for the normalisation
    reference = per_pair * (n_windows * n_centers + n_windows + n_centers)
    return {
        "vectorised_s": fast,
        "reference_s_estimated": reference,
        "target_s": 2.0,
        "reference_sample_pairs": sample_pairs,
        "speedup": reference / fast,
        "meets_target": fast <= 2.0,
    }


def _fit_accumulations_loop(model, phi_H, phi_T, windows):
    """Eqs. 5 and 14 accumulated one window at a time (the plain reference)."""
    n_c, n_i = phi_T.shape[1], phi_H.shape[1]
    Sigma_TH = np.zeros((n_c, n_i))
    for t in range(len(phi_H)):
        Sigma_TH += np.outer(phi_T[t], phi_H[t]) / len(phi_H)
    B = np.zeros_like(model.B_ao_)
    successor = windows.successor
    weights = model.observation_weights(windows.middle_observation)
    for t in np.flatnonzero(successor >= 0):
        action = windows.middle_action[t]
        left = model.U_.T @ phi_T[successor[t]]
        right = phi_H[t] @ model._V_S_inv
        for i in range(B.shape[1]):
            B[action, i] += weights[t, i] * np.outer(left, right) / model.action_counts_[action]
    return Sigma_TH, B


def bench_fit_and_update(rng, n_windows, window):
    n_steps = n_windows + 2 * window - 1
    trajectory = Trajectory(rng.integers(6, size=n_steps), rng.normal(size=(n_steps, 8)))
    model = TPSR(rank=5, window=window, features="string", n_centers=342, n_symbols=12)
    fit = _median_seconds(lambda: model.fit(trajectory), 3)
    # reference: the same features, accumulations looped over windows
    from psrcore.data import suffix_windows

    windows = suffix_windows(trajectory, window)
    phi_H, phi_T = model._fit_window_features(windows, np.random.default_rng(0))
    start = time.perf_counter()
    _fit_accumulations_loop(model, phi_H, phi_T, windows)
    loop_part = time.perf_counter() - start
    start = time.perf_counter()
    model._fit_state_space(phi_H, phi_T)
    model._fit_operators(windows, phi_H, phi_T)
    vectorised_part = time.perf_counter() - start

    b = model.initial_state()
    steps = list(zip(trajectory.actions[:500], trajectory.observations[:500], strict=True))
    fast = _median_seconds(lambda: [model.update(b, a, o) for a, o in steps], 5) / len(steps)
    centres, bandwidth = model.observation_centers_, model.observation_bandwidth_

    def update_loop(a, o):
        kernel = [math.exp(-float(np.sum((o - c) ** 2)) / (2 * bandwidth**2)) for c in centres]
        Z = sum(kernel)
        B = sum((k / Z) * model.B_ao_[a, i] for i, k in enumerate(kernel))
        b_next = B @ b
        return b_next / (model.b_inf_ @ b_next)

    reference = _median_seconds(lambda: [update_loop(a, o) for a, o in steps], 5) / len(steps)
    return (
        {
            "vectorised_s": fit,
            "target_s": 5.0,
            "meets_target": fit <= 5.0,
            "accumulations_vectorised_s": vectorised_part,
            "accumulations_loop_s": loop_part,
        },
        {
            "vectorised_ms": fast * 1e3,
            "reference_loop_ms": reference * 1e3,
            "target_ms": 0.2,
            "speedup": reference / fast,
            "meets_target": fast * 1e3 <= 0.2,
        },
    )


def run(output, *, windows=1312, centers=342, window=5, sample_pairs=2000, threads=1):
    """Time the string-kernel features, the fit and the filter update; write ``output``.

    Parameters
    ----------
    output : str or Path
        JSON file to write.
    windows : int
        Training windows (random symbol strings and trajectory).
    centers : int
        String-kernel centres.
    window : int
        Window length of the TPSR (the strings are twice as long).
    sample_pairs : int
        Pairs the per-pair reference kernel is timed on.
    threads : int
        BLAS threads.

    Returns
    -------
    dict
        What was written: the summary, ``string_kernel_features``, ``fit``, ``filter_update``.
    """
    rng = np.random.default_rng(0)
    with limit_blas_threads(threads):
        kernel = {
            f"p{p}": bench_string_kernel(rng, windows, centers, 2 * window, p, sample_pairs)
            for p in (3, 5)
        }
        fit, update = bench_fit_and_update(rng, windows, window)
    result = {
        "seconds": fit["vectorised_s"],
        "target_seconds": fit["target_s"],
        "meets_target": fit["meets_target"],
        "benchmark": "tpsr",
        "n_windows": windows,
        "n_centers": centers,
        "window": window,
        "string_kernel_features": kernel,
        "fit": fit,
        "filter_update": update,
    }
    save_json(output, result)
    print(result)
    return result


def main(argv=None):
    """The command line: each option of :func:`run` as a flag (left out: its default)."""
    call_from_command_line(run, argv, __doc__.splitlines()[0])


if __name__ == "__main__":
    main()
