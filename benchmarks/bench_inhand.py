"""Benchmark of the Drake in-hand world (paper 000, Sec. IV-A): wall seconds per action.

Builds one world per setting, the default parameters and ``REFERENCE_SETTING`` (every motion
simulated, ``kinematic_carry=False``: the world before the kinematic carry), then times the same
``n_actions`` random push actions (each: kinematic placement, push until contact plus
overshoot, return, settle, taxel read-out) on one core, alternating the worlds action by action
so that a shared machine's load falls on both alike; ``speedup_over_reference`` is their ratio
of mean seconds per action. Target: <= 1 s per action.

With ``--train`` (the pipeline's exploration chunks), ``--selection`` and
``--plan-selection`` (both stages' choices), it also times the
closed loop of §V-C for each policy (``psrcore.experiments.inhand.POLICIES``) on the figure
point's TPSR: per push the simulation, the filter update and the policy (for ``informative``
the mutual information of every push), plus value iteration once per goal. The random pushes
above are the plain reference (simulation alone); target: <= 1 s per push, planning included.
Value iteration alone is timed per paper goal on the same B-space beside the dense masked sum
it replaced (``psrcore.planning._embedded_reference``).

With ``--time-steps`` it weighs a coarser plant time step against fidelity: a world at the
finest of them drives ``--fidelity-actions`` random pushes, and before each push every other
world is put in its state (``InHandWorld.snapshot``/``restore``) and takes the same push; per
time step it records the seconds per push and how far the turn of the marker and the haptic
observation fall from the finest world's (today's 2 ms among them shows the present error).

The summary (``seconds``, ``target_seconds``, ``meets_target``) is the default world's seconds
per random push.

Usage: ``run(output, n_actions=..., ...)``, or
python benchmarks/bench_inhand.py --output results/bench/inhand.json
"""

import time

import numpy as np

from envs_drake.inhand import N_ACTIONS, InHandParams, InHandWorld, _wrap_degrees
from psrcore.artifacts import load_model
from psrcore.data import load_trajectories
from psrcore.experiments.inhand import (
    PAPER_GOALS,
    closed_loop_policy,
    execute_goals,
    populate_point,
    read_point_chosen,
)
from psrcore.planning._embedded_reference import dense_value_iteration
from psrcore.utils import limit_blas_threads, save_json
from psrcore.utils.cli import call_from_command_line

TARGET_SECONDS_PER_ACTION = 1.0
REFERENCE_SETTING = {"kinematic_carry": False}


def bench_actions(settings, seed, n_actions):
    """Time the same ``n_actions`` random actions in a fresh world per setting, interleaved.

    Parameters
    ----------
    settings : mapping of str to dict
        Overrides of ``InHandParams(seed=seed)`` per setting.
    seed : int
    n_actions : int

    Returns
    -------
    dict of str to dict
        Per setting the wall and simulated seconds per action (mean and median).
    """
    worlds, build_seconds = {}, {}
    for name, overrides in settings.items():
        start = time.perf_counter()
        worlds[name] = InHandWorld(InHandParams(seed=seed, **overrides))
        build_seconds[name] = time.perf_counter() - start
    actions = np.random.default_rng(seed).integers(N_ACTIONS, size=n_actions)
    simulated_start = {name: world.plant_context.get_time() for name, world in worlds.items()}
    walls = {name: np.empty(n_actions) for name in worlds}
    for index, action in enumerate(actions):
        for name, world in worlds.items():
            start = time.perf_counter()
            world.step(int(action))
            walls[name][index] = time.perf_counter() - start
    timings = {}
    for name, world in worlds.items():
        wall = float(walls[name].sum())
        simulated = world.plant_context.get_time() - simulated_start[name]
        seconds_per_action = wall / n_actions
        timings[name] = {
            "params": settings[name],
            "n_actions": n_actions,
            "time_step_s": world.params.time_step,
            "build_and_reset_s": build_seconds[name],
            "seconds_per_action": seconds_per_action,
            "median_seconds_per_action": float(np.median(walls[name])),
            "simulated_seconds_per_action": simulated / n_actions,
            "real_time_factor": simulated / wall,
            "target_seconds_per_action": TARGET_SECONDS_PER_ACTION,
            "meets_target": seconds_per_action <= TARGET_SECONDS_PER_ACTION,
            "actions_histogram": np.bincount(actions, minlength=N_ACTIONS).tolist(),
        }
    return timings


def bench_time_steps(seed, n_actions, time_steps):
    """Same states, same pushes at each plant time step; the finest is the reference.

    Returns the finest world's mean absolute turn and, per time step (str of seconds),
    ``seconds_per_action`` and, against the finest, the absolute turn difference (deg: mean,
    95th percentile, max) and the mean absolute observation difference relative to the mean
    absolute observation.
    """
    time_steps = sorted(time_steps)
    worlds = {step: InHandWorld(InHandParams(seed=seed, time_step=step)) for step in time_steps}
    reference = worlds[time_steps[0]]
    actions = np.random.default_rng(seed).integers(N_ACTIONS, size=n_actions)
    walls = {step: np.empty(n_actions) for step in time_steps}
    turns = {step: np.empty(n_actions) for step in time_steps}
    observations = {step: [] for step in time_steps}
    for index, action in enumerate(actions):
        state, before = reference.snapshot(), reference.marker_angle_deg()
        for step in time_steps[::-1]:  # the reference last: the others start from its state
            world = worlds[step]
            world.restore(state)
            start = time.perf_counter()
            observation, _ = world.step(int(action))
            walls[step][index] = time.perf_counter() - start
            turns[step][index] = _wrap_degrees(world.marker_angle_deg() - before)
            observations[step].append(observation)
    exact = np.asarray(observations[time_steps[0]])
    result = {}
    for step in time_steps:
        turn_error = np.abs(turns[step] - turns[time_steps[0]])
        observation_error = np.abs(np.asarray(observations[step]) - exact).mean()
        result[str(step)] = {
            "seconds_per_action": float(walls[step].mean()),
            "speedup_over_finest": float(walls[time_steps[0]].sum() / walls[step].sum()),
            "turn_error_mean_deg": float(turn_error.mean()),
            "turn_error_p95_deg": float(np.percentile(turn_error, 95)),
            "turn_error_max_deg": float(turn_error.max()),
            "observation_relative_error": float(observation_error / np.abs(exact).mean()),
        }
    return {
        "n_actions": n_actions,
        "reference_time_step_s": time_steps[0],
        "mean_abs_turn_deg": float(np.abs(turns[time_steps[0]]).mean()),
        "per_step": result,
    }


class _TimedWorld:
    """The world with the wall time of its steps summed (the rest is planning)."""

    def __init__(self, world):
        self.world, self.seconds, self.steps = world, 0.0, 0

    def step(self, action):
        start = time.perf_counter()
        result = self.world.step(action)
        self.seconds += time.perf_counter() - start
        self.steps += 1
        return result


def bench_closed_loop(params, fitted, embedded, max_steps, policy):
    """Seconds per push of one closed-loop run of the four goals with ``policy``."""
    world = _TimedWorld(InHandWorld(params))
    start = time.perf_counter()
    executions = execute_goals(
        fitted, embedded, world, PAPER_GOALS, max_steps, None,
        world.world.marker_angle_deg(), closed_loop_policy(policy, fitted, embedded, world.world),
    )  # fmt: skip
    wall = time.perf_counter() - start
    seconds_per_push = wall / world.steps
    return {
        "pushes": world.steps,
        "informative_pushes": int(executions["informative"].sum()),
        "goals_reached": int(executions.groupby("goal_index")["reached"].last().sum()),
        "seconds_per_push": seconds_per_push,
        "simulation_seconds_per_push": world.seconds / world.steps,
        "planning_seconds_per_push": (wall - world.seconds) / world.steps,
        "meets_target": seconds_per_push <= TARGET_SECONDS_PER_ACTION,
    }


def bench_value_iteration(space, repeats=3):
    """Value iteration for each paper goal: ``plan`` (pooled samples, one bincount a sweep)
    beside the dense (A, n, k) masked sum it replaced, interleaved, best of ``repeats``."""
    pooled, dense, difference = [], [], 0.0
    for goal in PAPER_GOALS:
        times = {"pooled": [], "dense": []}
        for _ in range(repeats):
            start = time.perf_counter()
            space.plan(goal)
            times["pooled"].append(time.perf_counter() - start)
            start = time.perf_counter()
            values, _ = dense_value_iteration(space, goal)
            times["dense"].append(time.perf_counter() - start)
        pooled.append(min(times["pooled"]))
        dense.append(min(times["dense"]))
        difference = max(difference, float(np.abs(space.values_ - values).max()))
    return {
        "embedded_states": len(space.states_),
        "pooled_seconds_per_goal": float(np.mean(pooled)),
        "dense_seconds_per_goal": float(np.mean(dense)),
        "speedup": float(np.sum(dense) / np.sum(pooled)),
        "max_abs_value_difference": difference,
    }


def run(
    output,
    *,
    n_actions=30,
    seed=0,
    train: tuple[str, ...] = (),
    selection=None,
    plan_selection=None,
    point: dict | None = None,
    fitted=None,
    model: dict | None = None,
    space: dict | None = None,
    tune: dict | None = None,
    plan_tune: dict | None = None,
    policies: tuple[str, ...] = (),
    goals_max_steps=5,
    time_steps: tuple[float, ...] = (),
    fidelity_actions=60,
):
    """Time random pushes, and with ``train`` the closed loops; write the JSON to ``output``.

    Parameters
    ----------
    output : str or Path
        JSON file to write.
    n_actions : int
        Random pushes timed per world.
    seed : int
        Seed of the worlds and of the pushes.
    train : sequence of str, optional
        The pipeline's exploration chunks (.npz); none: no closed loops, no value iteration.
    selection, plan_selection : str, optional
        ``inhand_selection.csv`` and ``inhand_plan_selection.csv`` (both stages' choices).
    point : dict, optional
        The figure point: ``features``, ``rank``, ``n_windows``, ``seed``.
    fitted : str, optional
        The point's fitted TPSR (rule inhand_fit, .npz).
    model, space, tune, plan_tune : dict, optional
        The config's ``inhand.model``, ``inhand.space``, ``inhand.tune`` and
        ``inhand.plan_tune`` (default: empty).
    policies : sequence of str
        Policies of the timed closed loops.
    goals_max_steps : int
        Pushes per goal in a closed loop.
    time_steps : sequence of float
        Plant time steps (s) to weigh against fidelity, the finest the reference; none: no
        such comparison.
    fidelity_actions : int
        Pushes of that comparison.

    Returns
    -------
    dict
        What was written: the summary, the default world's timing (top level), ``reference``,
        ``speedup_over_reference`` and, as asked, ``time_steps``, ``value_iteration`` and
        ``closed_loop``.
    """
    params = InHandParams(seed=seed)
    with limit_blas_threads(1):
        timings = bench_actions({"default": {}, "reference": REFERENCE_SETTING}, seed, n_actions)
        default = timings["default"]
        result = {
            "seconds": default["seconds_per_action"],
            "target_seconds": default["target_seconds_per_action"],
            **default,
            "reference": timings["reference"],
            "speedup_over_reference": timings["reference"]["seconds_per_action"]
            / default["seconds_per_action"],
        }
        if time_steps:
            result["time_steps"] = bench_time_steps(seed, fidelity_actions, time_steps)
        if train:
            trace = [t for path in train for t in load_trajectories(path)]
            point = {**point, "variant": "selected"}
            chosen = read_point_chosen(
                selection, plan_selection, point, tune or {}, plan_tune or {}
            )
            fitted, _ = load_model(fitted)
            embedded = populate_point(fitted, trace, point, model or {}, space or {}, chosen)
            result["value_iteration"] = bench_value_iteration(embedded)
            result["closed_loop"] = {
                policy: bench_closed_loop(params, fitted, embedded, goals_max_steps, policy)
                for policy in policies
            }
    save_json(output, result)
    _print_summary(result)
    return result


def _print_summary(result):
    print(
        f"{result['seconds_per_action']:.3f} s per action (target <= 1 s); reference"
        f" {REFERENCE_SETTING}: {result['reference']['seconds_per_action']:.3f} s,"
        f" {result['speedup_over_reference']:.2f}x"
    )
    if "value_iteration" in result:
        plan = result["value_iteration"]
        pooled, dense = plan["pooled_seconds_per_goal"], plan["dense_seconds_per_goal"]
        print(f"value iteration: {pooled * 1000:.1f} ms per goal, dense {dense * 1000:.1f} ms")
    for step, row in result.get("time_steps", {}).get("per_step", {}).items():
        error, worst = row["turn_error_mean_deg"], row["turn_error_max_deg"]
        print(f"time step {step} s: {row['seconds_per_action']:.3f} s per push, turn within"
              f" {error:.3f} deg (max {worst:.2f})")  # fmt: skip
    for policy, loop in result.get("closed_loop", {}).items():
        print(f"closed loop {policy}: {loop['seconds_per_push']:.3f} s per push "
              f"({loop['planning_seconds_per_push'] * 1000:.1f} ms planning)")  # fmt: skip


def main(argv=None):
    """The command line: each option of :func:`run` as a flag (left out: its default)."""
    call_from_command_line(run, argv, __doc__.splitlines()[0])


if __name__ == "__main__":
    main()
