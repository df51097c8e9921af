"""Benchmark of the Drake in-hand world (paper 000, Sec. IV-A): wall seconds per action.

Builds one world with the default parameters, then times ``n_actions`` random push actions
(each: kinematic placement, push until contact plus overshoot, return, settle, taxel
read-out) on one core. Target: <= 1 s per action.

Usage: python benchmarks/bench_inhand.py --output results/bench/inhand.json
"""

import argparse
import time

import numpy as np

from envs_drake.inhand import InHandParams, InHandWorld
from psrcore.utils import limit_blas_threads, save_json

TARGET_SECONDS_PER_ACTION = 1.0


def bench_actions(params, n_actions):
    """Return timings of ``n_actions`` random actions from a fresh world."""
    start = time.perf_counter()
    world = InHandWorld(params)
    build_seconds = time.perf_counter() - start
    actions = world.rng.integers(world.n_actions, size=n_actions)
    simulated_start = world.plant_context.get_time()
    start = time.perf_counter()
    for action in actions:
        world.step(int(action))
    wall = time.perf_counter() - start
    simulated = world.plant_context.get_time() - simulated_start
    seconds_per_action = wall / n_actions
    return {
        "n_actions": n_actions,
        "time_step_s": params.time_step,
        "build_and_reset_s": build_seconds,
        "seconds_per_action": seconds_per_action,
        "simulated_seconds_per_action": simulated / n_actions,
        "real_time_factor": simulated / wall,
        "target_seconds_per_action": TARGET_SECONDS_PER_ACTION,
        "meets_target": seconds_per_action <= TARGET_SECONDS_PER_ACTION,
        "actions_histogram": np.bincount(actions, minlength=world.n_actions).tolist(),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", required=True, help="JSON file to write")
    parser.add_argument("--n-actions", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    with limit_blas_threads(1):
        result = bench_actions(InHandParams(seed=args.seed), args.n_actions)
    save_json(args.output, result)
    print(f"{result['seconds_per_action']:.3f} s per action (target <= 1 s)")


if __name__ == "__main__":
    main()
