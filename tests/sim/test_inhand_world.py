"""The Drake in-hand world of paper 000 (Sec. IV-A, Fig. 2): pushes, haptics, divergence."""

import numpy as np
import pytest

pytest.importorskip("pydrake")

from envs_drake.inhand import (  # noqa: E402  (after the importorskip)
    InHandParams,
    InHandWorld,
    SimulationDiverged,
    simulate_episodes,
)

pytestmark = pytest.mark.drake

# Small durations: 4 ms steps and a short first settle keep the whole file well under 2 min.
FAST = {"time_step": 4e-3, "initial_settle_time": 0.1}
N_EPISODES, N_ACTIONS = 2, 6


def _angle_change(before, after):
    return (after - before + 180.0) % 360.0 - 180.0


@pytest.fixture(scope="module")
def world():
    return InHandWorld(InHandParams(seed=1, **FAST))


@pytest.fixture(scope="module")
def episodes():
    return simulate_episodes(InHandParams(seed=3, **FAST), N_EPISODES, N_ACTIONS)


@pytest.mark.parametrize("tilt_index", [0, 1, 2])
def test_down_and_up_pushes_turn_the_marker_opposite_ways(world, tilt_index):
    # start with the marker level in the world, where both pushes touch the table
    level = -world.params.tilt_angles_deg[tilt_index]
    world.reset(level)
    world.step(tilt_index)  # downwards: the paper's actions 1-3
    turned_by_down = _angle_change(level, world.marker_angle_deg())
    world.reset(level)
    world.step(3 + tilt_index)  # upwards: the paper's actions 4-6
    turned_by_up = _angle_change(level, world.marker_angle_deg())
    assert turned_by_down > 5.0
    assert turned_by_up < -5.0


def test_marker_is_held_by_friction_without_edge_contact(world):
    # pointing straight up the marker never reaches beyond the edge at tilt 0
    world.reset(90.0)
    settled = world.marker_angle_deg()
    assert abs(settled - 90.0) < 0.5
    for action in (1, 4):
        world.step(action)
        assert abs(_angle_change(settled, world.marker_angle_deg())) < 0.5


@pytest.mark.parametrize(("angle", "action"), [(45.0, 0), (0.0, 4), (-45.0, 5)])
def test_kinematic_carry_matches_simulating_every_motion(angle, action):
    # the return once the marker is off the table is a kinematic re-placement; pushes from
    # the marker level in the world (as above) touch the table
    turns, forces = [], []
    for carry in (False, True):
        world = InHandWorld(InHandParams(seed=1, kinematic_carry=carry, **FAST))
        world.reset(angle)
        world.step(action)
        turns.append(_angle_change(angle, world.marker_angle_deg()))
        forces.append(world.pad_normal_forces())
    assert abs(turns[0]) > 3.0  # the push turned the marker
    assert abs(turns[1] - turns[0]) < 0.2
    np.testing.assert_allclose(forces[1], forces[0], rtol=0.02)


def test_a_push_that_cannot_reach_the_table_is_not_simulated(world):
    # pointing straight up at tilt 0 no part of the marker is beyond the edge
    world.reset(90.0)
    start = world.plant_context.get_time()
    world.step(1)
    assert world.plant_context.get_time() - start == pytest.approx(2 * world.params.settle_time)


def test_labels_are_the_angle_plus_small_noise(world):
    world.reset(10.0)
    errors = []
    for action in (2, 3, 0, 5):
        _, label = world.step(action)
        errors.append(_angle_change(world.marker_angle_deg(), label))
    assert np.max(np.abs(errors)) < 5 * world.params.label_noise_deg
    assert np.std(errors) > 0


def test_grasp_survives_random_episodes(episodes):
    assert len(episodes) == N_EPISODES
    for trace in episodes:
        assert trace.actions.shape == (N_ACTIONS,)
        assert trace.observations.shape == (N_ACTIONS, InHandWorld.n_features)
        assert trace.labels.shape == (N_ACTIONS,)
        assert np.all(np.isfinite(trace.observations))
        assert set(np.unique(trace.actions)) <= set(range(InHandWorld.n_actions))
    assert max(np.ptp(trace.labels) for trace in episodes) > 5.0  # the marker moved


def test_each_episode_starts_from_a_new_placement(episodes):
    # uniform over (-90, 90): two draws this far apart are the re-grasp, not a push
    first_labels = [trace.labels[0] for trace in episodes]
    assert abs(first_labels[0] - first_labels[1]) > 25.0
    assert all(-120.0 < label < 120.0 for trace in episodes for label in trace.labels)


def test_same_seed_reproduces_the_episodes_exactly(episodes):
    again = simulate_episodes(InHandParams(seed=3, **FAST), N_EPISODES, N_ACTIONS)
    for trace, repeated in zip(episodes, again, strict=True):
        np.testing.assert_array_equal(repeated.actions, trace.actions)
        np.testing.assert_array_equal(repeated.observations, trace.observations)
        np.testing.assert_array_equal(repeated.labels, trace.labels)


def test_progress_callback_sees_every_step():
    calls = []
    simulate_episodes(InHandParams(seed=4, **FAST), 2, 1, progress=lambda *a: calls.append(a))
    assert calls == [(1, 2), (2, 2)]


def test_taxel_forces_sum_to_drakes_contact_force(world):
    world.reset(20.0)
    world.step(2)
    world.step(4)
    images = world.taxel_images()
    assert images.shape == (2, *world.params.taxel_grid_shape)
    assert np.all(images >= 0)
    np.testing.assert_allclose(images.sum(axis=(1, 2)), world.pad_normal_forces(), rtol=0.05)
    np.testing.assert_allclose(world.pad_normal_forces(), world.params.squeeze_force, rtol=0.1)


def test_every_angle_between_the_stops_has_a_push_each_way(world):
    # The one-push turn map every 5 deg: a push turns the marker by >= 3 deg to larger and
    # to smaller angles, except towards the stop it rests on. Pushes are tried from the tilt
    # that holds the marker most nearly level (they touch the table most surely) until one
    # turns it far enough each way.
    stop = world.params.palm_stop_deg
    tilts = np.asarray(world.params.tilt_angles_deg)
    for angle in np.arange(-stop, stop + 1e-9, 5.0):
        for direction, actions in ((1.0, (0, 1, 2)), (-1.0, (3, 4, 5))):
            if direction * angle >= stop:
                continue
            turns = []
            for tilt_index in np.argsort(np.abs(angle + tilts)):
                world.reset(angle)
                world.step(actions[tilt_index])
                turns.append(_angle_change(angle, world.marker_angle_deg()))
                if direction * turns[-1] >= 3.0:
                    break
            assert direction * max(turns, key=lambda t: direction * t) >= 3.0, (angle, turns)


def test_the_palm_stops_bound_the_marker_angle(world):
    stop = world.params.palm_stop_deg
    for angle, action in ((stop - 5.0, 0), (5.0 - stop, 5)):  # pushed towards a stop
        world.reset(angle)
        for _ in range(2):
            world.step(action)
            assert abs(world.marker_angle_deg()) <= stop + 1.0
    with pytest.raises(ValueError, match="must be within the palm stops"):
        world.reset(stop + 10.0)


@pytest.mark.parametrize("angle", [20.0, -40.0])
def test_haptic_features_do_not_disambiguate_the_marker_angle(episodes, angle):
    # Fig. 2(b) right: the marker pointing one way or the opposite way (180 degrees apart)
    # presses the same strip into the pads, while 20 degrees of turn is clearly visible.
    # Without the palm stops the marker can be placed at both angles.
    world = InHandWorld(InHandParams(seed=1, palm_stop_deg=None, **FAST))
    spread = np.concatenate([trace.observations for trace in episodes]).std(axis=0)
    features = world.reset(angle)
    opposite = world.reset(angle + 180.0)
    turned = world.reset(angle + 20.0)
    ambiguous_distance = np.linalg.norm((features - opposite) / spread)
    turned_distance = np.linalg.norm((features - turned) / spread)
    assert ambiguous_distance < 1.0
    assert ambiguous_distance < 0.3 * turned_distance


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("time_step", 0.0),
        ("squeeze_force", -1.0),
        ("push_effort_limit", float("nan")),
        ("overshoot", 0.5),
        ("seed", -1),
        ("tilt_angles_deg", (0.0, 10.0)),
        ("taxel_grid_shape", (4, 1)),
        ("initial_angle_range_deg", (10.0, -10.0)),
        ("min_grip_fraction", 1.5),
        ("label_noise_deg", -0.1),
        ("palm_stop_deg", 200.0),
        ("kinematic_carry", 1),
        ("initial_angle_range_deg", (-100.0, 90.0)),
    ],
)
def test_bad_params_name_the_field(field, value):
    with pytest.raises(ValueError, match=f"InHandParams.{field}="):
        InHandParams(**{field: value})


def test_a_restored_snapshot_continues_like_the_original():
    # Drake is deterministic: a fresh world put in another's state takes the same push alike
    original = InHandWorld(InHandParams(seed=1, **FAST))
    original.reset(30.0)
    original.step(0)
    copy = InHandWorld(InHandParams(seed=2, **FAST))
    copy.restore(original.snapshot())
    assert copy.marker_angle_deg() == original.marker_angle_deg()
    observations = [world.step(4)[0] for world in (original, copy)]
    np.testing.assert_array_equal(observations[1], observations[0])
    assert copy.marker_angle_deg() == original.marker_angle_deg()
    with pytest.raises(ValueError, match="snapshot has shape"):
        copy.restore(original.snapshot()[:-1])


def test_bad_action_is_rejected(world):
    with pytest.raises(ValueError, match="action=6"):
        world.step(6)
    with pytest.raises(TypeError, match="action="):
        world.step(1.0)


@pytest.mark.parametrize("squeeze_force", [0.02, 300.0])
def test_dropping_or_crushing_the_marker_is_detected(squeeze_force):
    params = InHandParams(seed=7, squeeze_force=squeeze_force, **FAST)
    with pytest.raises(SimulationDiverged, match=r"seed=7, step=0\): lost grasp"):
        InHandWorld(params)


def test_nan_state_is_detected_with_seed_and_step():
    world = InHandWorld(InHandParams(seed=5, **FAST))
    world.step(1)
    world.step(4)
    state = world.plant_context.get_mutable_discrete_state_vector()
    values = state.CopyToVector()
    values[0] = np.nan  # the slider position
    state.SetFromVector(values)
    with pytest.raises(SimulationDiverged, match=r"seed=5, step=3\)"):
        world.step(1)


@pytest.mark.parametrize(
    ("n_episodes", "n_actions", "bad"), [(1, 0, "n_actions=0"), (0, 3, "n_episodes=0")]
)
def test_episode_sizes_are_validated(n_episodes, n_actions, bad):
    with pytest.raises(ValueError, match=bad):
        simulate_episodes(InHandParams(**FAST), n_episodes, n_actions)
