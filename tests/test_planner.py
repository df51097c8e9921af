"""MIPlanner: exact Bayes filtering over objects x aspects, policies and episodes."""

import numpy as np
import pytest

from psrcore.domains.arcube import ARCubeWorld
from psrcore.planning._reference import _outcome_distribution, information_gains_loop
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
