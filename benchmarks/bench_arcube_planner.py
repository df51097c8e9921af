"""Benchmark: time to select one action with 1000 ARcubes (paper 003, Fig. 8).

Greedy MI (eqs. 6, 8, 9) and the two-step lookahead, each timed on the beliefs
its policy meets in real recognition runs (uniform start and every later
posterior), beside today's code on the same beliefs in the same process
(``psrcore.planning._reference``): one dense joint table per action, the
lookahead one posterior at a time, and for greedy also the plain loop over
states. Targets: greedy median <= 2 ms per action, lookahead median <= 20 ms
(each belief planned afresh; the run's plan cache would make repeats free).
The chosen actions must agree up to ties (1e-9) and the gains to 1e-12 bits.

Usage: python benchmarks/bench_arcube_planner.py --output results/bench/arcube_planner.json
"""

import argparse
import os
import platform
import time

import numpy as np

from psrcore.domains.arcube import ARCubeWorld
from psrcore.planning._reference import (
    information_gains_loop,
    information_gains_per_action,
    select_action_reference,
)
from psrcore.planning.belief import MIPlanner, run_trials
from psrcore.utils import limit_blas_threads, save_json


def _beliefs_from_runs(planner, world, n_beliefs, seed=0):
    """The first ``n_beliefs`` beliefs met by ``planner`` in runs of seeds seed, seed + 1, ..."""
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
    seconds, results = [], []
    for belief in beliefs:
        start = time.perf_counter()
        results.append(function(belief))
        seconds.append(time.perf_counter() - start)
    return np.array(seconds), results


def _fresh(planner):
    """select_action without the plan cache: every belief planned afresh."""

    def select(belief):
        planner._plan_cache.clear()
        return planner.select_action(belief, None)

    return select


def _summary(seconds):
    return {
        "beliefs": len(seconds),
        "median_s": float(np.median(seconds)),
        "mean_s": float(np.mean(seconds)),
        "max_s": float(np.max(seconds)),
    }


def _greedy(world, n_beliefs, n_loop_beliefs):
    planner = MIPlanner(world, policy="greedy_mi")
    beliefs = _beliefs_from_runs(planner, world, n_beliefs)
    planner.select_action(beliefs[0], None)  # warm-up
    fast, chosen = _time_each(lambda b: planner.select_action(b, None), beliefs)
    today, chosen_today = _time_each(lambda b: select_action_reference(planner, b), beliefs)
    loop, _ = _time_each(
        lambda b: int(np.argmax(information_gains_loop(world, b))), beliefs[:n_loop_beliefs]
    )
    gains = [
        (planner.information_gains(b), information_gains_per_action(planner, b)) for b in beliefs
    ]
    return {
        "outcome_statistics": _summary(fast),
        "todays_code": _summary(today),
        "loop_over_states": _summary(loop),
        "speedup_median": float(np.median(today) / np.median(fast)),
        "max_abs_gain_difference_bits": max(float(np.abs(a - b).max()) for a, b in gains),
        # the reference's gain of the chosen action below its best (0: same choice up to ties)
        "max_chosen_gain_shortfall_bits": max(
            float(ref.max() - ref[a]) for a, (_, ref) in zip(chosen, gains, strict=True)
        ),
        "same_action_as_todays_code": int(
            sum(a == b for a, b in zip(chosen, chosen_today, strict=True))
        ),
        "target_median_s": 0.002,
        "meets_target": bool(np.median(fast) <= 0.002),
    }


def _lookahead(world, n_trials, entropy_threshold):
    planner = MIPlanner(world, policy="lookahead_mi", entropy_threshold=entropy_threshold)
    beliefs = [b for seed in range(n_trials) for b in _episode_beliefs(planner, world, seed)]
    fast, chosen = _time_each(_fresh(planner), beliefs)
    today, chosen_today = _time_each(lambda b: select_action_reference(planner, b), beliefs)
    # as the experiment counts it: the plan cache plans the uniform start once per planner
    first = [
        not np.array_equal(b, planner.initial_belief()) or k == 0 for k, b in enumerate(beliefs)
    ]
    return {
        "episodes": n_trials,
        "entropy_threshold_bits": entropy_threshold,
        "outcome_statistics": _summary(fast),
        "todays_code": _summary(today),
        "speedup_median": float(np.median(today) / np.median(fast)),
        "speedup_total": float(today.sum() / fast.sum()),
        "mean_s_per_action_with_plan_cache": {
            "outcome_statistics": float(fast[first].sum() / len(beliefs)),
            "todays_code": float(today[first].sum() / len(beliefs)),
        },
        "same_action_as_todays_code": int(
            sum(a == b for a, b in zip(chosen, chosen_today, strict=True))
        ),
        "target_median_s": 0.020,
        "meets_target": bool(np.median(fast) <= 0.020),
    }


def _episode_beliefs(planner, world, seed):
    """Every belief at which ``planner`` selects an action in the run of ``seed``."""
    [(_, run)] = run_trials(world, planner, 1, seed)
    belief, beliefs = planner.initial_belief(), []
    for action, outcome in zip(run.actions, run.outcomes, strict=True):
        beliefs.append(belief)
        belief = planner.update(belief, action, outcome)
    return beliefs


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-objects", type=int, default=1000)
    parser.add_argument("--beliefs", type=int, default=20)
    parser.add_argument("--reference-beliefs", type=int, default=3)  # loop over states
    parser.add_argument("--lookahead-trials", type=int, default=2)
    parser.add_argument("--entropy-threshold", type=float, default=0.01)
    parser.add_argument("--detection-noise", type=float, default=0.05)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--output", required=True)
    args = parser.parse_args(argv)

    world = ARCubeWorld(args.n_objects, detection_noise=args.detection_noise, random_state=0)
    with limit_blas_threads(args.threads):
        greedy = _greedy(world, args.beliefs, args.reference_beliefs)
        lookahead = _lookahead(world, args.lookahead_trials, args.entropy_threshold)
    result = {
        "benchmark": "arcube_select_action",
        "n_objects": args.n_objects,
        "n_states": world.n_objects * world.n_aspects,
        "n_actions": world.n_actions,
        "greedy_mi": greedy,
        "lookahead_mi": lookahead,
        "meets_target": greedy["meets_target"] and lookahead["meets_target"],
        "paper_s": 2.29,
        "load_average": list(os.getloadavg()),
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
    }
    save_json(args.output, result)
    print(result)


if __name__ == "__main__":
    main()
