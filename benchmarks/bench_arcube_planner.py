"""Benchmark: time to select one action with 1000 ARcubes (paper 003, Fig. 8).

Greedy MI (eqs. 6, 8, 9) is timed on the beliefs its policy meets in real
recognition runs (uniform start and every later posterior), beside today's code
on the same beliefs in the same process (``psrcore._reference.mi_planner``: one
dense joint table per action, and the plain loop over states). The two-step
lookahead is timed per action over whole recognition runs, as the experiment
records it (the plan cache on: the uniform start is planned once per planner),
beside the same runs with today's per-posterior recursion. Targets: median
<= 2 ms per greedy action and <= 20 ms per lookahead action. The chosen
actions must agree (greedy up to ties of 1e-9 bits; the lookahead's runs
action for action) and the gains to 1e-12 bits. The summary (``seconds``, ``target_seconds``,
``meets_target``) is the greedy median beside its target, and whether both targets are met.

Usage: ``run(output, n_objects=..., ...)``, or
python benchmarks/bench_arcube_planner.py --output results/bench/arcube_planner.json
"""

import os
import platform
import time

import numpy as np

from psrcore._reference.mi_planner import (
    action_costs_recursive,
    information_gains_loop,
    information_gains_per_action,
    select_action_reference,
)
from psrcore.domains.arcube import ARCubeWorld
from psrcore.planning.belief import MIPlanner, run_trials
from psrcore.utils import limit_blas_threads, save_json
from psrcore.utils.cli import call_from_command_line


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


def _todays_planner(world, **kwargs):
    """A planner whose action values come from today's code (the plan cache as before)."""
    planner = MIPlanner(world, **kwargs)
    planner._action_costs = lambda belief, objects, depth: action_costs_recursive(
        planner, belief, objects, depth
    )
    planner.information_gains = lambda belief, objects=None: information_gains_per_action(
        planner, belief, objects
    )
    return planner


def _lookahead(world, n_trials, entropy_threshold):
    """Per-action planning times of whole recognition runs, as the experiment records them.

    The plan cache is on, as in the runs: the uniform start is planned once per planner.
    """
    kwargs = {"policy": "lookahead_mi", "entropy_threshold": entropy_threshold}
    fast_runs = run_trials(world, MIPlanner(world, **kwargs), n_trials, seed=0)
    todays_runs = run_trials(world, _todays_planner(world, **kwargs), n_trials, seed=0)
    fast = np.concatenate([run.planning_times for _, run in fast_runs])
    today = np.concatenate([run.planning_times for _, run in todays_runs])
    same = all(
        a.actions == b.actions and a.outcomes == b.outcomes
        for (_, a), (_, b) in zip(fast_runs, todays_runs, strict=True)
    )
    return {
        "episodes": n_trials,
        "entropy_threshold_bits": entropy_threshold,
        "outcome_statistics": _summary(fast),
        "todays_code": _summary(today),
        "speedup_median": float(np.median(today) / np.median(fast)),
        "speedup_total": float(today.sum() / fast.sum()),
        "same_episodes_as_todays_code": bool(same),
        "target_median_s": 0.020,
        "meets_target": bool(np.median(fast) <= 0.020),
    }


def run(
    output,
    *,
    n_objects=1000,
    beliefs=20,
    reference_beliefs=3,
    lookahead_trials=2,
    entropy_threshold=0.01,
    detection_noise=0.05,
    threads=1,
):
    """Time greedy MI and the lookahead with ``n_objects`` ARcubes; write the JSON to ``output``.

    Parameters
    ----------
    output : str or Path
        JSON file to write.
    n_objects : int
        ARcubes of the world.
    beliefs : int
        Beliefs greedy MI is timed on (met in recognition runs).
    reference_beliefs : int
        Of those, the first ones the plain loop over states is timed on.
    lookahead_trials : int
        Recognition runs the lookahead is timed over.
    entropy_threshold : float
        Entropy (bits) at which a lookahead run stops.
    detection_noise : float
        The world's detection noise.
    threads : int
        BLAS threads.

    Returns
    -------
    dict
        What was written: the summary, ``greedy_mi``, ``lookahead_mi`` and the world's size.
    """
    world = ARCubeWorld(n_objects, detection_noise=detection_noise, random_state=0)
    with limit_blas_threads(threads):
        greedy = _greedy(world, beliefs, reference_beliefs)
        lookahead = _lookahead(world, lookahead_trials, entropy_threshold)
    result = {
        "seconds": greedy["outcome_statistics"]["median_s"],
        "target_seconds": greedy["target_median_s"],
        "meets_target": greedy["meets_target"] and lookahead["meets_target"],
        "benchmark": "arcube_select_action",
        "n_objects": n_objects,
        "n_states": world.n_objects * world.n_aspects,
        "n_actions": world.n_actions,
        "greedy_mi": greedy,
        "lookahead_mi": lookahead,
        "paper_s": 2.29,
        "load_average": list(os.getloadavg()),
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
    }
    save_json(output, result)
    print(result)
    return result


def main(argv=None):
    """The command line: each option of :func:`run` as a flag (left out: its default)."""
    call_from_command_line(run, argv, __doc__.splitlines()[0])


if __name__ == "__main__":
    main()
