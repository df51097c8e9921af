"""The Drake arm + depth camera world of paper 001 (Sec. V, Fig. 3A): motion, depth, stretch."""

import numpy as np
import pytest

pytest.importorskip("pydrake")

from envs_drake.wam import (  # noqa: E402  (after the importorskip)
    CHUNK_ARRAYS,
    JOINT_NAMES,
    NO_RETURN,
    POSITION_LOWER,
    POSITION_UPPER,
    VELOCITY_LIMITS,
    CableStretch,
    MotorBabbler,
    SimulationDiverged,
    WamParams,
    WamWorld,
    camera_pose,
    depth_from_millimetres,
    depth_to_millimetres,
    params_metadata,
    simulate_babbling,
    storage_arrays,
)

pytestmark = pytest.mark.drake

# Short chunks and warm-ups keep the whole file well under a minute and a half on one core.
FAST = {"warmup_frames": 5}
N_CHUNK = 40
HOME = np.array([0.0, 0.6, 0.0, 1.2, 0.0, 0.4, 0.0])  # elbow bent in front of the camera


@pytest.fixture(scope="module")
def world():
    return WamWorld(WamParams(seed=1))


@pytest.fixture(scope="module")
def chunk():
    return simulate_babbling(WamParams(seed=3, **FAST), N_CHUNK, start_frame=1000)


def _settle(world, command, n_frames):
    for _ in range(n_frames):
        world.step(command)


def test_model_matches_the_wam_joint_axes_and_limits(world):
    plant, arm = world.handles.plant, world.handles.arm
    joints = [plant.GetJointByName(name, arm) for name in JOINT_NAMES]
    axes = np.array([joint.revolute_axis() for joint in joints])
    np.testing.assert_array_equal(np.abs(axes).argmax(axis=1), [2, 1, 2, 1, 2, 1, 2])  # z y z y..
    lower = [joint.position_lower_limits()[0] for joint in joints]
    upper = [joint.position_upper_limits()[0] for joint in joints]
    velocity = [joint.velocity_upper_limits()[0] for joint in joints]
    np.testing.assert_array_equal(lower, POSITION_LOWER)
    np.testing.assert_array_equal(upper, POSITION_UPPER)
    np.testing.assert_array_equal(velocity, VELOCITY_LIMITS)
    assert plant.num_actuators() == 7


def test_camera_looks_at_the_target_with_image_up_along_world_z():
    X_WC = camera_pose([1.5, 0.0, 0.7], [0.0, 0.0, 0.65])
    R_WC = X_WC.rotation().matrix()
    towards_target = np.array([-1.5, 0.0, -0.05]) / np.linalg.norm([-1.5, 0.0, -0.05])
    np.testing.assert_allclose(R_WC[:, 2], towards_target, atol=1e-12)  # optical axis +z_C
    assert R_WC[2, 1] < -0.99  # +y_C (image down) points down
    assert np.linalg.det(R_WC) == pytest.approx(1.0)


def test_commanded_motion_moves_the_arm(world):
    world.reset(HOME)
    start = world.joint_positions().copy()
    target = HOME + np.array([0.3, -0.2, 0.3, 0.3, 0.3, 0.3, 0.5])
    for fraction in np.linspace(0.0, 1.0, 30)[1:]:  # 1 s ramp, 0.5 rad/s at most
        world.step(HOME + fraction * (target - HOME))
    _settle(world, target, 15)
    moved = world.joint_positions() - start
    np.testing.assert_allclose(moved, target - HOME, atol=0.06)
    # the encoders follow the command closely; the true links sag by the stretch
    np.testing.assert_allclose(world.encoder_positions(), target, atol=5e-3)
    np.testing.assert_allclose(world.joint_positions(), target - world.stretch.delta, atol=5e-3)


def test_depth_image_sees_the_arm_move(world):
    world.reset(HOME)
    folded = world.observe()
    world.reset(HOME + np.array([0.8, 0.0, 0.0, -0.9, 0.0, 0.0, 0.0]))
    stretched = world.observe()
    params = world.params
    assert folded.shape == (params.image_height, params.image_width)
    assert folded.dtype == np.float32
    near, far = params.depth_range
    valid = folded != NO_RETURN
    assert valid.mean() > 0.99  # the wall, floor and table give a finite backdrop
    assert np.all((folded[valid] >= near) & (folded[valid] <= far))
    changed = np.abs(folded - stretched) > 0.05
    assert 0.02 < changed.mean() < 0.5
    # the arm is in front of the wall: the nearest pixels are much nearer than the backdrop
    assert folded.min() < np.median(folded) - 0.5


def test_babbling_chunk_has_the_documented_arrays(chunk):
    params = WamParams(seed=3, **FAST)
    n_pixels = params.image_height * params.image_width
    assert set(chunk) == set(CHUNK_ARRAYS)
    assert chunk["observations"].shape == (N_CHUNK, n_pixels)
    assert chunk["observations"].dtype == np.float32
    for name in CHUNK_ARRAYS[2:]:
        if name != "observations":
            assert chunk[name].shape == (N_CHUNK, 7), name
            assert chunk[name].dtype == np.float64, name
    np.testing.assert_array_equal(chunk["frame_index"], 1000 + np.arange(N_CHUNK))
    np.testing.assert_allclose(np.diff(chunk["time"]), 1 / 30, atol=1e-9)
    np.testing.assert_array_equal(
        chunk["encoder_errors"], chunk["encoder_positions"] - chunk["joint_positions"]
    )
    assert np.all(np.isfinite(chunk["observations"]))
    assert np.abs(np.diff(chunk["observations"], axis=0)).max() > 0.1  # the arm moved


def test_same_seed_and_start_frame_reproduce_the_chunk(chunk):
    again = simulate_babbling(WamParams(seed=3, **FAST), N_CHUNK, start_frame=1000)
    for name in CHUNK_ARRAYS:
        np.testing.assert_array_equal(again[name], chunk[name], err_msg=name)
    other = simulate_babbling(WamParams(seed=3, **FAST), 3, start_frame=0)
    assert not np.allclose(other["actions"][0], chunk["actions"][0])


def test_babbling_stays_within_joint_and_velocity_limits(chunk):
    params = WamParams(seed=3, **FAST)
    actions = chunk["actions"]
    assert np.all((actions >= params.babbling_lower) & (actions <= params.babbling_upper))
    command_speed = np.abs(np.diff(actions, axis=0)) * params.frame_rate
    assert np.all(command_speed <= np.array(params.velocity_limits) + 1e-9)
    true = chunk["joint_positions"]
    assert np.all((true >= POSITION_LOWER) & (true <= POSITION_UPPER))
    assert np.all(np.abs(chunk["joint_velocities"]) <= 1.5 * np.array(params.velocity_limits))


def test_babbler_draws_moves_within_the_box_at_bounded_speed():
    params = WamParams(babbling_speed_fraction=(0.3, 0.6))
    rng = np.random.default_rng(0)
    babbler = MotorBabbler(params, rng, lambda q: np.ones(len(q), dtype=bool))
    commands = np.array([babbler.next_command() for _ in range(3000)])
    assert np.all((commands >= params.babbling_lower) & (commands <= params.babbling_upper))
    speed = np.abs(np.diff(commands, axis=0)) * params.frame_rate
    fastest = speed.max(axis=1) / np.max(speed / params.velocity_limits, axis=1).clip(1e-12)
    assert np.all(speed <= 0.6 * np.array(params.velocity_limits) + 1e-9)
    assert np.max(speed / params.velocity_limits) > 0.5  # some moves reach the upper speeds
    assert np.isfinite(fastest).all()
    # targets are uniform in the box: the commands cover most of every joint's range
    coverage = np.ptp(commands, axis=0) / np.subtract(params.babbling_upper, params.babbling_lower)
    assert np.all(coverage > 0.7)


def test_babbling_keeps_the_arm_above_the_table(world):
    hand_in_table = np.array([0.0, 1.6, 0.0, 1.5, 0.0, 0.0, 0.0])  # shoulder and elbow down
    clear = world.is_clear(np.array([HOME, hand_in_table]))
    np.testing.assert_array_equal(clear, [True, False])


def test_play_operator_gives_torque_dependent_error_with_hysteresis():
    stiffness, half_width = np.full(7, 400.0), 2e-3
    stretch = CableStretch(stiffness, half_width, 0.0, np.random.default_rng(0))
    torques = np.concatenate([np.linspace(0, 8, 50), np.linspace(8, 0, 50)])
    stretch.reset(np.zeros(7))
    errors = np.array([stretch.update(np.full(7, tau))[3] for tau in torques])
    rising, falling = errors[25], errors[74]  # the same torque, 4.08 N m, on both branches
    assert torques[25] == pytest.approx(torques[74])
    assert rising == pytest.approx(torques[25] / 400 - half_width)
    assert falling == pytest.approx(torques[74] / 400 + half_width)
    assert errors[49] > errors[10] > 0  # grows with torque


def test_encoder_error_grows_with_torque_and_differs_rising_and_falling(world):
    # Fig. 3A: sweep joint 4 up and back down; its gravity torque rises and falls
    params = world.params
    world.reset(HOME * [1, 1, 1, 0, 1, 1, 1])
    sweep = np.concatenate([np.linspace(0.0, 2.4, 60), np.linspace(2.4, 0.0, 60)])
    errors, torques = [], []
    for angle in sweep:
        world.step(np.concatenate([HOME[:3], [angle], HOME[4:]]))
        errors.append(world.encoder_positions()[3] - world.joint_positions()[3])
        torques.append(world.joint_torques()[3])
    errors, torques = np.array(errors), np.array(torques)
    k, h = params.stretch_stiffness[3], params.backlash_half_width
    # error ~ torque / k, within the play band and the torque noise
    assert np.corrcoef(errors, torques)[0, 1] > 0.95
    assert np.all(np.abs(errors - torques / k) <= h + 4 * params.torque_noise_fraction * 10 / k)
    assert np.abs(errors).max() > 0.01  # about the paper's 1 degree
    # the same joint angle is read differently on the way up and on the way down
    up, down = errors[5:55], errors[65:115][::-1]
    assert np.mean(np.abs(up - down)) > h


def test_nan_state_is_detected_with_seed_and_frame():
    world = WamWorld(WamParams(seed=5))
    world.reset(HOME, frame=1)
    world.step(HOME)
    state = world.plant_context.get_mutable_discrete_state_vector()
    values = state.CopyToVector()
    values[3] = np.nan  # joint 4
    state.SetFromVector(values)
    with pytest.raises(SimulationDiverged, match=r"seed=5, frame=2\): the state has NaN"):
        world.step(HOME)


def test_long_effort_saturation_is_detected():
    world = WamWorld(WamParams(seed=6, max_saturated_frames=3))
    world.reset(HOME)
    # joint 6 is ramped past its limit at 1.6 rad, which holds it while the PD pushes on
    ramp = [np.r_[HOME[:5], angle, HOME[6]] for angle in np.linspace(0.4, 3.0, 80)]
    with pytest.raises(SimulationDiverged, match=r"seed=6, frame=\d+\): joints \[6\] at their"):
        for command in ramp:
            world.step(command)
    assert world.frame > 20  # not at once: only after the joint reached its limit


def test_velocity_blow_up_is_detected():
    world = WamWorld(WamParams(seed=7))
    world.reset(HOME, frame=10)
    with pytest.raises(SimulationDiverged, match=r"seed=7, frame=10\): joints \[6\] too fast"):
        world.step(HOME + [0, 0, 0, 0, 0, 1.0, 0])  # 1 rad in one frame: v_d = 30 rad/s


def test_bad_command_is_rejected(world):
    with pytest.raises(ValueError, match="command must be 7 finite"):
        world.step(np.zeros(6))
    with pytest.raises(ValueError, match="command must be 7 finite"):
        world.step(np.full(7, np.nan))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("seed", -1),
        ("time_step", 0.0),
        ("time_step", 0.02),
        ("frame_rate", float("nan")),
        ("image_width", 4),
        ("image_height", 48.0),
        ("fov_y_deg", 170.0),
        ("camera_position", (1.0, 0.0)),
        ("camera_target", (1.5, 0.0, 0.7)),
        ("depth_range", (2.0, 1.0)),
        ("kp", (1.0,) * 6),
        ("kd", (1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 1.0)),
        ("velocity_limits", (5.0,) * 7),
        ("babbling_lower", (-3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)),
        ("babbling_upper", (-1.5, -1.4, -2.0, -0.6, -2.5, -1.4, -2.5)),
        ("babbling_speed_fraction", (0.5, 1.5)),
        ("stretch_stiffness", (0.0,) * 7),
        ("backlash_half_width", -1e-3),
        ("torque_noise_fraction", float("inf")),
        ("warmup_frames", -1),
        ("max_velocity_factor", 1.0),
        ("max_saturated_frames", 0),
    ],
)
def test_bad_params_name_the_field(field, value):
    with pytest.raises(ValueError, match=f"WamParams.{field}="):
        WamParams(**{field: value})


def test_chunk_length_and_start_are_validated():
    with pytest.raises(ValueError, match="n_frames=0"):
        simulate_babbling(WamParams(), 0)
    with pytest.raises(TypeError, match="n_frames="):
        simulate_babbling(WamParams(), 2.0)
    with pytest.raises(ValueError, match="start_frame=-1"):
        simulate_babbling(WamParams(), 1, start_frame=-1)


def test_progress_callback_sees_every_recorded_frame():
    calls = []
    simulate_babbling(
        WamParams(seed=4, warmup_frames=0), 2, progress=lambda *args: calls.append(args)
    )
    assert calls == [(1, 2), (2, 2)]


def test_depth_millimetres_round_trip_and_no_return():
    depth = np.array([[0.5, 1.2344, np.inf], [np.nan, NO_RETURN, 4.5]], dtype=np.float32)
    millimetres = depth_to_millimetres(depth)
    assert millimetres.dtype == np.uint16
    np.testing.assert_array_equal(millimetres, [[500, 1234, 0], [0, 0, 4500]])
    back = depth_from_millimetres(millimetres)
    assert back.dtype == np.float32
    np.testing.assert_allclose(back, [[0.5, 1.234, 0.0], [0.0, 0.0, 4.5]], atol=1e-6)


def test_chunk_is_stored_without_pickle(chunk, tmp_path):
    from psrcore.utils import load_npz, save_npz

    params = WamParams(seed=3, **FAST)
    path = tmp_path / "chunk.npz"
    save_npz(path, storage_arrays(chunk), metadata={"params": params_metadata(params)})
    arrays, sidecar = load_npz(path)
    assert arrays["depth_mm"].dtype == np.uint16
    assert "observations" not in arrays
    np.testing.assert_allclose(
        depth_from_millimetres(arrays["depth_mm"]), chunk["observations"], atol=5e-4
    )
    np.testing.assert_array_equal(arrays["actions"], chunk["actions"])
    assert (
        WamParams(
            **{
                k: tuple(v) if isinstance(v, list) else v
                for k, v in sidecar["metadata"]["params"].items()
            }
        )
        == params
    )
