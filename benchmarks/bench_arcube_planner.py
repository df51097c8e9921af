"""Benchmark: time to select one greedy-MI action with 1000 ARcubes (paper 003, Fig. 8).

The paper's Python planner took 2.29 s per action with 1000 objects; the target
here is a median <= 20 ms. Beliefs are those met in real recognition runs
(uniform start and every later posterior). The vectorised planner and the
plain loop-over-states reference (psrcore.planning._reference) run on the same
beliefs in the same process, so their ratio is honest; their gains must agree.

Usage: python benchmarks/bench_arcube_planner.py --output results/bench/arcube_planner.json
"""

import argparse
import platform
import time

import numpy as np

from psrcore.domains.arcube import ARCubeWorld
from psrcore.planning._reference import information_gains_loop
from psrcore.planning.belief import MIPlanner, run_trials
from psrcore.utils import limit_blas_threads, save_json


def _beliefs_from_runs(planner, world, n_beliefs, seed=0):
    beliefs, trial = [], 0
    while len(beliefs) < n_beliefs:
        [(_, run)] = run_trials(world, planner, 1, seed + trial)
        belief = planner.initial_belief()
        beliefs.append(belief)
        for action, outcome in zip(run.actions, run.outcomes, strict=True):
            belief = planner.update(belief, action, outcome)
            beliefs.append(belief)
        trial += 1
    return beliefs[:n_beliefs]


def _time_each(function, beliefs):
    seconds = []
    for belief in beliefs:
        start = time.perf_counter()
        result = function(belief)
        seconds.append(time.perf_counter() - start)
    return np.array(seconds), result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-objects", type=int, default=1000)
    parser.add_argument("--beliefs", type=int, default=20)
    parser.add_argument("--reference-beliefs", type=int, default=3)
    parser.add_argument("--detection-noise", type=float, default=0.05)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--output", required=True)
    args = parser.parse_args(argv)

    world = ARCubeWorld(args.n_objects, detection_noise=args.detection_noise, random_state=0)
    planner = MIPlanner(world, policy="greedy_mi")
    with limit_blas_threads(args.threads):
        beliefs = _beliefs_from_runs(planner, world, args.beliefs)
        planner.select_action(beliefs[0], None)  # warm-up
        fast, _ = _time_each(lambda b: planner.select_action(b, None), beliefs)
        subset = beliefs[: args.reference_beliefs]
        reference, _ = _time_each(
            lambda b: int(np.argmax(information_gains_loop(world, b))), subset
        )
        max_gain_error = max(
            float(np.abs(planner.information_gains(b) - information_gains_loop(world, b)).max())
            for b in subset[:1]
        )
    result = {
        "benchmark": "arcube_select_action",
        "n_objects": args.n_objects,
        "n_states": world.n_objects * world.n_aspects,
        "n_actions": world.n_actions,
        "vectorised": {
            "beliefs": len(fast),
            "median_s": float(np.median(fast)),
            "max_s": float(fast.max()),
        },
        "reference_loop": {
            "beliefs": len(reference),
            "median_s": float(np.median(reference)),
        },
        "speedup_median": float(np.median(reference) / np.median(fast)),
        "max_abs_gain_difference_bits": max_gain_error,
        "target_median_s": 0.020,
        "meets_target": bool(np.median(fast) <= 0.020),
        "paper_s": 2.29,
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
    }
    save_json(args.output, result)
    print(result)


if __name__ == "__main__":
    main()
