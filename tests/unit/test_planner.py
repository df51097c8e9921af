"""MIPlanner: exact Bayes filtering over objects x aspects, policies and episodes."""

import numpy as np
import pytest

from psrcore._reference.mi_planner import (
    _outcome_distribution,
    action_costs_recursive,
    information_gains_loop,
    information_gains_per_action,
    select_action_reference,
)
from psrcore.domains.arcube import ARCubeWorld
from psrcore.planning.belief import MIPlanner, entropy, run_trials


@pytest.fixture(scope="module")
def world():
    return ARCubeWorld(12, detection_noise=0.05, random_state=1)


def _brute_force_posterior(world, actions, outcomes):
    """Enumerate every start state, roll it forward and multiply likelihoods (eq. 7)."""
    epsilon = world.detection_noise
    confusion = np.full((13, 13), epsilon / 12)
    np.fill_diagonal(confusion, 1 - epsilon)
    posterior = np.zeros((world.n_objects, world.n_aspects))
    for obj in range(world.n_objects):
        for start in range(world.n_aspects):
            aspect, weight = start, 1.0
            for action, outcome in zip(actions, outcomes, strict=True):
                aspect = world.next_aspect[action, aspect]
                weight *= _outcome_distribution(world, action, obj, aspect, confusion, epsilon)[
                    outcome
                ]
            posterior[obj, aspect] += weight
    return posterior / posterior.sum()


def test_belief_filter_equals_brute_force_bayes(world):
    planner = MIPlanner(world, policy="random")
    rng = np.random.default_rng(4)
    belief, aspect, actions, outcomes = planner.initial_belief(), 7, [], []
    for _ in range(6):
        action = int(rng.integers(world.n_actions))
        aspect, outcome = world.step(5, aspect, action, rng)
        belief = planner.update(belief, action, outcome)
        actions.append(action)
        outcomes.append(outcome)
        np.testing.assert_allclose(belief, _brute_force_posterior(world, actions, outcomes))


def test_information_gains_equal_loop_reference(world):
    planner = MIPlanner(world)
    rng = np.random.default_rng(5)
    for belief in (planner.initial_belief(), rng.dirichlet(np.ones(12 * 24)).reshape(12, 24)):
        np.testing.assert_allclose(
            planner.information_gains(belief), information_gains_loop(world, belief), atol=1e-12
        )


def _beliefs_met(world, policy, n_trials, seed=0, **kwargs):
    """Every belief a planner meets in ``n_trials`` recognition runs (uniform start first)."""
    planner = MIPlanner(world, policy=policy, **kwargs)
    beliefs = []
    for _, run in run_trials(world, planner, n_trials, seed):
        belief = planner.initial_belief()
        beliefs.append(belief)
        for action, outcome in zip(run.actions, run.outcomes, strict=True):
            belief = planner.update(belief, action, outcome)
            beliefs.append(belief)
    return beliefs


def test_information_gains_equal_dense_tables_at_1000_objects():
    """Outcome statistics vs one dense joint table per action (eq. 9): within 1e-12 bits."""
    world = ARCubeWorld(1000, detection_noise=0.05, random_state=0)
    planner = MIPlanner(world)
    for belief in _beliefs_met(world, "greedy_mi", 2):
        np.testing.assert_allclose(
            planner.information_gains(belief),
            information_gains_per_action(planner, belief),
            rtol=0,
            atol=1e-12,
        )


@pytest.mark.parametrize(
    ("n_objects", "depth", "noise", "beliefs"),
    [(100, 2, 0.05, slice(0, 4)), (10, 3, 0.05, slice(2, 4)), (30, 2, 0.0, slice(0, 4))],
)
def test_lookahead_costs_equal_the_recursion(n_objects, depth, noise, beliefs):
    """Batched expectimax vs one posterior at a time: within 1e-12 actions.

    Depth 3 expands many segments per level (on beliefs later in a run: the
    reference takes seconds per belief there).
    """
    world = ARCubeWorld(n_objects, detection_noise=noise, random_state=1)
    planner = MIPlanner(
        world, policy="lookahead_mi", lookahead_depth=depth, outcome_tolerance=0.005
    )
    for belief in _beliefs_met(world, "greedy_mi", 2)[beliefs]:
        sub_belief, sub_objects = planner._prune(belief, None)
        np.testing.assert_allclose(
            planner._action_costs(sub_belief, sub_objects, depth),
            action_costs_recursive(planner, sub_belief, sub_objects, depth),
            rtol=0,
            atol=1e-12,
        )


def test_chosen_actions_are_optimal_for_the_reference():
    """Greedy and lookahead choices have the reference's best value (ties within 1e-9)."""
    world = ARCubeWorld(100, detection_noise=0.05, random_state=2)
    greedy = MIPlanner(world)
    lookahead = MIPlanner(world, policy="lookahead_mi")
    for belief in _beliefs_met(world, "lookahead_mi", 2):
        gains = information_gains_per_action(greedy, belief)
        assert gains[greedy.select_action(belief, None)] >= gains.max() - 1e-9
        sub_belief, sub_objects = lookahead._prune(belief, None)
        costs = action_costs_recursive(lookahead, sub_belief, sub_objects, 2)
        assert costs[lookahead.select_action(belief, None)] <= costs.min() + 1e-9


def test_greedy_ties_go_to_the_first_action(world):
    planner = MIPlanner(world)
    gains = planner.information_gains(planner.initial_belief())
    views = [world.action_index(a) for a in ("ROTATE+Y", "ROTATE-Y", "ORBIT+Z", "ORBIT-Z")]
    assert np.ptp(gains[views]) < 1e-12  # the four views are equivalent from a uniform belief
    assert planner.select_action(planner.initial_belief(), None) == min(views)


def test_plan_cache_keeps_the_belief_it_reuses(world, monkeypatch):
    planner = MIPlanner(world, policy="lookahead_mi")
    planned = []
    monkeypatch.setattr(
        planner, "_action_costs", lambda *args: planned.append(1) or np.zeros(world.n_actions)
    )
    uniform = planner.initial_belief()
    rng = np.random.default_rng(0)
    for _ in range(40):  # more beliefs than the cache holds, the uniform one among them
        planner.select_action(uniform, None)
        planner.select_action(rng.dirichlet(np.ones(uniform.size)).reshape(uniform.shape), None)
    assert len(planned) == 41


def test_grasp_is_uninformative_and_views_beat_tracking(world):
    gains = MIPlanner(world).information_gains(MIPlanner(world).initial_belief())
    assert gains[world.action_index("GRASP")] == pytest.approx(0.0, abs=1e-12)
    assert np.all(gains >= -1e-12)
    view = [world.action_index(a) for a in ("ROTATE+Y", "ROTATE-Y", "ORBIT+Z", "ORBIT-Z")]
    assert gains[view].min() > gains[:13].max()


def test_true_object_never_loses_all_belief_without_noise():
    world = ARCubeWorld(30, detection_noise=0.0, random_state=2)
    planner = MIPlanner(world, policy="random", max_actions=15, entropy_threshold=1e-6)
    for true_object, run in run_trials(world, planner, 10, seed=8):
        assert min(p[true_object] for p in run.object_posteriors) > 0


@pytest.mark.parametrize("policy", ["greedy_mi", "lookahead_mi"])
def test_mi_policies_recognise_every_object(policy):
    world = ARCubeWorld(10, detection_noise=0.05, random_state=0)
    planner = MIPlanner(world, policy=policy, entropy_threshold=0.05)
    results = run_trials(world, planner, 8, seed=0)
    for true_object, run in results:
        assert run.recognised_object == true_object
        assert run.entropies[-1] < 0.05 <= run.entropies[-2]
        assert len(run.planning_times) == run.n_actions == len(run.outcomes)
        assert run.entropies[0] == pytest.approx(np.log2(10))
        assert entropy(run.object_posteriors[-1]) == pytest.approx(run.entropies[-1])


def test_greedy_needs_fewer_actions_than_random():
    world = ARCubeWorld(30, detection_noise=0.05, random_state=0)
    greedy = [r.n_actions for _, r in run_trials(world, MIPlanner(world), 10, seed=1)]
    random = [
        r.n_actions for _, r in run_trials(world, MIPlanner(world, policy="random"), 10, seed=1)
    ]
    assert np.mean(greedy) < np.mean(random)


def test_step_cap_reports_no_object():
    world = ARCubeWorld(100, detection_noise=0.05, random_state=0)
    planner = MIPlanner(world, policy="greedy_mi", max_actions=1)
    [(_, run)] = run_trials(world, planner, 1, seed=0)
    assert run.n_actions == 1 and run.recognised_object == -1


def test_trials_are_reproducible(world):
    planner = MIPlanner(world, policy="random")
    first = run_trials(world, planner, 3, seed=11)
    second = run_trials(world, planner, 3, seed=11)
    for (o1, r1), (o2, r2) in zip(first, second, strict=True):
        assert o1 == o2 and r1.actions == r2.actions and r1.outcomes == r2.outcomes


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"policy": "oracle"}, "policy='oracle' must be one of"),
        ({"entropy_threshold": 0}, "entropy_threshold=0 must be > 0"),
        ({"max_actions": 0}, "max_actions=0 must be >= 1"),
        ({"lookahead_depth": 0}, "lookahead_depth=0 must be >= 1"),
        ({"information_rate": 0.0}, "information_rate=0.0 must be a finite number > 0"),
        ({"outcome_tolerance": 1.0}, r"outcome_tolerance=1.0 must be in \[0, 1\)"),
    ],
)
def test_bad_planner_parameters(world, kwargs, match):
    with pytest.raises(ValueError, match=match):
        MIPlanner(world, **kwargs)


@pytest.mark.parametrize("policy", ["greedy_mi", "lookahead_mi"])
def test_episodes_equal_those_of_the_reference_code(policy, monkeypatch):
    """Same presentations, same actions and statuses as the code before the outcome statistics."""
    world = ARCubeWorld(30, detection_noise=0.05, random_state=3)
    planner = MIPlanner(world, policy=policy, entropy_threshold=0.01)
    fast = run_trials(world, planner, 4, seed=2)
    monkeypatch.setattr(
        planner, "select_action", lambda belief, rng: select_action_reference(planner, belief)
    )
    reference = run_trials(world, planner, 4, seed=2)
    for (o1, r1), (o2, r2) in zip(fast, reference, strict=True):
        assert o1 == o2 and r1.actions == r2.actions and r1.outcomes == r2.outcomes
        np.testing.assert_allclose(r1.entropies, r2.entropies, rtol=0, atol=1e-12)
