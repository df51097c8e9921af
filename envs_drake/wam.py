"""Arm + depth camera world of paper 001: a WAM-like arm babbling in front of a depth camera.

Paper 001, Sec. V: a Kinect depth camera about 1.5 m away watches a 7-DoF Barrett WAM; at 30
frames per second the robot sends a 7-D joint-position command and receives a depth image. The
training trace is motor babbling: the arm moves at random velocities to targets drawn uniformly
in the joint box, within velocity and joint limits (Sec. V-B.1). The WAM is cable driven; its
motor encoders read the joint angle off the motor side, so the reading deviates from the true
joint angle as a stochastic function of torque, with hysteresis (Fig. 3A).

Frames (monogram notation): W world (table top at z = 0, the arm's mounting plate at the
origin, the camera on +x looking towards -x), C the depth camera (+z along the optical axis,
+x right, +y down, Drake's convention), B the arm's ``base_link``.

Cable stretch (``/work/shared/notes/drake.md``): per joint the stretch is
``delta = play_h(tau (1 + sigma eps) / k)``: the torque ``tau`` the joint's cable carries, with a
small torque-proportional noise, over the cable stiffness ``k``, through the play (backlash)
operator of half-width ``h``, which gives the hysteresis (:class:`CableStretch`). The servo
closes on the encoder: the true joint is driven to ``q_cmd - delta`` and the encoder reports
``q_true + delta``, so the encoder follows the command while the link the camera sees sags by
``delta``. The stretch stays out of the desired velocity (differentiating it destabilises the
loop) and is updated once per frame. ``tau`` is the links' inverse dynamics along the commanded
motion (:meth:`WamWorld.joint_torques`), not the actuator output: the servo's response to a
stretch update would feed straight back into the stretch and, with ``kp > k``, diverge.

Control is SAP's implicit PD per joint with gravity feed-forward on the actuation port (else
joint 2 saturates). Within a frame the PD set point ramps linearly from the previous command to
the new one (a first-order hold), so the desired velocity is the finite difference of the
commands, as the WAM's own servo interpolates its 30 Hz set points; a set point that jumps
once per frame makes the arm ring and the actuator torque saw-tooth at 30 Hz.

Departures from the paper: depth only (no RGB); the encoders' stretch is the one error source
(no depth-camera noise); the Kinect's 640 x 480 is rendered at 64 x 48 or 160 x 120.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    ClippingRange,
    DepthRange,
    DepthRenderCamera,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineVtkParams,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.multibody.tree import MultibodyForces, PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.systems.sensors import CameraInfo, RgbdSensor
from pydrake.trajectories import PiecewisePolynomial

from envs_drake.plumbing import (
    SimulationDiverged,
    check_finite_state,
    is_count,
    model_path,
    params_metadata,
    render_in_calling_thread,
)
from envs_drake.wam_babbling import CableStretch, MotorBabbler
from envs_drake.wam_params import (
    ACTUATOR_NAMES,
    JOINT_NAMES,
    N_JOINTS,
    POSITION_LOWER,
    POSITION_UPPER,
    VELOCITY_LIMITS,
    WamParams,
)

__all__ = [
    "CHUNK_ARRAYS",
    "JOINT_NAMES",
    "NO_RETURN",
    "POSITION_LOWER",
    "POSITION_UPPER",
    "VELOCITY_LIMITS",
    "CableStretch",
    "MotorBabbler",
    "SimulationDiverged",
    "WamHandles",
    "WamParams",
    "WamWorld",
    "build_wam_world",
    "camera_pose",
    "chunk_rng",
    "depth_from_millimetres",
    "depth_to_millimetres",
    "params_metadata",
    "simulate_babbling",
    "storage_arrays",
]

NO_RETURN = 0.0  # depth value of pixels without a return (too near or too far), Kinect style
_RENDERER = "vtk"
_SATURATION = 0.99  # |tau| at or above this fraction of the effort limit counts as saturated
_TABLE_TOP_Z = 0.0
# Points that must clear the table and the base column: (link, p_LP) in the link frame L.
_CHECK_POINTS = (
    ("wam_link_4", (0.0, 0.0, 0.0)),  # elbow
    ("wam_link_5", (0.0, 0.0, 0.0)),  # wrist centre
    ("wam_link_7", (0.0, 0.0, 0.15)),  # finger tips
)
_BASE_COLUMN = (0.17, 0.45)  # radius and height (m) of the keep-out column around joint 1


@dataclass
class WamHandles:
    """What :func:`build_wam_world` returns: the diagram and the parts the world drives.

    Attributes
    ----------
    diagram : pydrake.systems.framework.Diagram
    plant : pydrake.multibody.plant.MultibodyPlant
    scene_graph : pydrake.geometry.SceneGraph
    arm, scene : ModelInstanceIndex
    desired_state_source : TrajectorySource
        PD set point ``(q_d, v_d)`` of the 7 joints: a first-order hold over the frame.
    feedforward_source : ConstantVectorSource
        Gravity feed-forward torques on the arm's actuation port, N m.
    camera : RgbdSensor
        The depth camera, welded to the world at ``X_WC``.
    X_WC : RigidTransform
        Pose of the camera frame C in the world.
    """

    diagram: object
    plant: object
    scene_graph: object
    arm: object
    scene: object
    desired_state_source: object
    feedforward_source: object
    camera: object
    X_WC: object


def camera_pose(position, target):
    """Pose ``X_WC`` of a camera at ``position`` looking at ``target`` with world +z up.

    Drake's camera frame C has +z along the optical axis, +x to the right and +y down.

    Parameters
    ----------
    position, target : array_like of shape (3,)
        In W, m.

    Returns
    -------
    RigidTransform
    """
    p_WC = np.asarray(position, dtype=float)
    z_C = np.asarray(target, dtype=float) - p_WC
    z_C /= np.linalg.norm(z_C)
    x_C = np.cross(z_C, [0.0, 0.0, 1.0])  # right = forward x up
    if np.linalg.norm(x_C) < 1e-6:
        raise ValueError("the camera must not look straight up or down (image up is world +z)")
    x_C /= np.linalg.norm(x_C)
    y_C = np.cross(z_C, x_C)  # down
    return RigidTransform(RotationMatrix(np.column_stack([x_C, y_C, z_C])), p_WC)


def build_wam_world(params):
    """Build the arm, backdrop and depth camera diagram of paper 001, Sec. V.

    Order: plant config (with the renderer) -> models -> Finalize -> controllers -> camera ->
    Build.

    Parameters
    ----------
    params : WamParams

    Returns
    -------
    WamHandles
    """
    render_in_calling_thread()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(params.plant, builder)
    scene_graph.AddRenderer(_RENDERER, MakeRenderEngineVtk(RenderEngineVtkParams()))
    parser = Parser(plant)
    arm = parser.AddModels(model_path("wam_arm.urdf"))[0]
    scene = parser.AddModels(model_path("wam_scene.sdf"))[0]
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link", arm))
    plant.Finalize()

    for name, p, d in zip(ACTUATOR_NAMES, params.kp, params.kd, strict=True):
        plant.GetJointActuatorByName(name, arm).set_controller_gains(PdControllerGains(p=p, d=d))
    # first-order hold between the frames' set points: q_d ramps, v_d is the finite difference
    desired_state_source = builder.AddNamedSystem(
        "wam_desired_state",
        TrajectorySource(_hold([0.0, 1.0], np.zeros(N_JOINTS), np.zeros(N_JOINTS)), 1),
    )
    builder.Connect(desired_state_source.get_output_port(), plant.get_desired_state_input_port(arm))
    feedforward_source = builder.AddNamedSystem(
        "wam_gravity_feedforward", ConstantVectorSource(np.zeros(N_JOINTS))
    )
    builder.Connect(feedforward_source.get_output_port(), plant.get_actuation_input_port(arm))

    X_WC = camera_pose(params.camera_position, params.camera_target)
    camera = builder.AddNamedSystem(
        "depth_camera",
        RgbdSensor(scene_graph.world_frame_id(), X_WC, _depth_camera(params), show_window=False),
    )
    builder.Connect(scene_graph.get_query_output_port(), camera.query_object_input_port())
    builder.ExportOutput(camera.depth_image_32F_output_port(), "depth_image")
    diagram = builder.Build()
    diagram.set_name("wam_world")
    return WamHandles(
        diagram=diagram,
        plant=plant,
        scene_graph=scene_graph,
        arm=arm,
        scene=scene,
        desired_state_source=desired_state_source,
        feedforward_source=feedforward_source,
        camera=camera,
        X_WC=X_WC,
    )


def _hold(times, start, end):
    """Straight line from ``start`` at ``times[0]`` to ``end`` at ``times[1]``."""
    return PiecewisePolynomial.FirstOrderHold(times, np.column_stack([start, end]))


def _depth_camera(params):
    near, far = params.depth_range
    intrinsics = CameraInfo(
        width=params.image_width, height=params.image_height, fov_y=np.radians(params.fov_y_deg)
    )
    core = RenderCameraCore(
        _RENDERER, intrinsics, ClippingRange(0.5 * near, 1.5 * far), RigidTransform()
    )
    return DepthRenderCamera(core, DepthRange(near, far))


def depth_to_millimetres(depth):
    """Depth in metres to ``uint16`` millimetres for storage (the Kinect's format).

    Parameters
    ----------
    depth : array_like of float
        Depth, m; pixels without a return hold ``NO_RETURN`` (0), ``inf`` or NaN.

    Returns
    -------
    ndarray of uint16, same shape
        Rounded millimetres; pixels without a return, and depths beyond 65.535 m, are 0.
    """
    depth = np.asarray(depth, dtype=np.float64)
    millimetres = np.rint(depth * 1000.0)
    valid = np.isfinite(millimetres) & (millimetres > 0) & (millimetres <= np.iinfo(np.uint16).max)
    return np.where(valid, millimetres, 0).astype(np.uint16)


def depth_from_millimetres(millimetres):
    """Inverse of :func:`depth_to_millimetres`: ``float32`` metres, 0 where there is no return."""
    return (np.asarray(millimetres, dtype=np.float32) / np.float32(1000.0)).astype(np.float32)


class WamWorld:
    """The arm + depth camera world under joint-position control at ``frame_rate``.

    One :meth:`step` is one frame of paper 001, Sec. V: the servo ramps its set point from the
    previous command to the new one over ``1 / frame_rate`` s (SAP PD plus gravity
    feed-forward), then the depth camera renders. The servo closes on the encoder (see
    :class:`CableStretch`), so the true joints follow the command minus the stretch.

    Parameters
    ----------
    params : WamParams
    rng : numpy.random.Generator, optional
        Source of the stretch noise; ``numpy.random.default_rng(params.seed)`` by default.

    Attributes
    ----------
    frame : int
        Index of the next frame (set by :meth:`reset`); error messages name it.
    command : ndarray of shape (7,)
        The last command, rad.
    stretch : CableStretch
    effort_limits : ndarray of shape (7,)
        Actuator effort limits from the URDF, N m.
    """

    n_joints = N_JOINTS

    def __init__(self, params, rng=None):
        if not isinstance(params, WamParams):
            raise TypeError(f"params must be WamParams, got {type(params).__name__}")
        self.params = params
        self.rng = np.random.default_rng(params.seed) if rng is None else rng
        self.handles = build_wam_world(params)
        self._simulator = Simulator(self.handles.diagram)
        self._root_context = self._simulator.get_mutable_context()
        plant, arm = self.handles.plant, self.handles.arm
        self._plant_context = plant.GetMyMutableContextFromRoot(self._root_context)
        self._camera_context = self.handles.camera.GetMyContextFromRoot(self._root_context)
        self._check_context = plant.CreateDefaultContext()  # for collision-free babbling
        self._check_frames = [
            (plant.GetBodyByName(link, arm).body_frame(), np.array(p_LP))
            for link, p_LP in _CHECK_POINTS
        ]
        self._forces = MultibodyForces(plant)
        actuators = [plant.GetJointActuatorByName(name, arm) for name in ACTUATOR_NAMES]
        self.effort_limits = np.array([actuator.effort_limit() for actuator in actuators])
        self.stretch = CableStretch(
            params.stretch_stiffness,
            params.backlash_half_width,
            params.torque_noise_fraction,
            self.rng,
        )
        self.frame = 0
        self.command = np.zeros(N_JOINTS)
        self._command_velocity = np.zeros(N_JOINTS)
        self._command_acceleration = np.zeros(N_JOINTS)
        self._saturated_frames = np.zeros(N_JOINTS, dtype=int)
        self._simulator.Initialize()
        self.reset(np.zeros(N_JOINTS))
        self._start_renderer()

    def _start_renderer(self):
        """Render once, so the renderer's one-time start-up is part of the build.

        The first depth image of a world sets up the VTK pipeline and has Mesa compile its
        shaders (llvmpipe, ~0.1 s with a warm shader cache, seconds with a cold one); every
        later frame costs ~1 ms at 64 x 48. Rendering reads the state and changes nothing.
        """
        self.observe()

    @property
    def plant_context(self):
        """The plant's mutable context inside the running simulation."""
        return self._plant_context

    def reset(self, positions, frame=0):
        """Place the arm at rest with its encoders reading ``positions`` (rad, shape (7,)).

        The stretch starts in the middle of its play band under the gravity torque and the true
        joints at ``positions - stretch``; ``frame`` is the index of the next frame.
        """
        positions = self._as_command(positions, "positions")
        plant, context, arm = self.handles.plant, self._plant_context, self.handles.arm
        plant.SetPositions(context, arm, positions)
        plant.SetVelocities(context, arm, np.zeros(N_JOINTS))
        self._command_velocity[:] = 0.0
        self._command_acceleration[:] = 0.0
        self.stretch.reset(self.joint_torques())
        plant.SetPositions(context, arm, positions - self.stretch.delta)
        self.command = positions
        self.frame = int(frame)
        self._saturated_frames[:] = 0
        target = positions - self.stretch.delta
        self._set_targets(target, target)

    def step(self, command, render=True):
        """Move to ``command`` over one frame, then render (paper 001, Sec. V).

        Parameters
        ----------
        command : array_like of shape (7,)
            Commanded joint positions, rad (what the encoders should read).
        render : bool
            False skips the depth image (warm-up frames, physics-only timing).

        Returns
        -------
        ndarray of float32, shape (image_height, image_width), or None
            Depth image, m; ``NO_RETURN`` where there is no return. None if not ``render``.

        Raises
        ------
        SimulationDiverged
            NaN state, a joint far beyond its limits or speed, or effort saturation for more
            than ``max_saturated_frames``; the message names the seed and the frame.
        """
        command = self._as_command(command, "command")
        rate = self.params.frame_rate
        velocity = (command - self.command) * rate
        self._command_acceleration = (velocity - self._command_velocity) * rate
        self._command_velocity = velocity
        # set point ramps from q_cmd,t-1 - delta to q_cmd,t - delta: v_d = (q_cmd,t - q_cmd,t-1)
        # * frame_rate, the stretch is an offset and stays out of v_d (drake.md)
        self._set_targets(self.command - self.stretch.delta, command - self.stretch.delta)
        self.command = command
        self._advance(1.0 / rate)
        self.stretch.update(self.joint_torques())
        self._check_state()
        self.frame += 1
        return self.observe() if render else None

    def observe(self):
        """Render the depth image of the current state; float32 (height, width), m."""
        image = self.handles.camera.depth_image_32F_output_port().Eval(self._camera_context)
        depth = np.array(image.data[:, :, 0], dtype=np.float32)
        depth[~np.isfinite(depth) | (depth <= 0)] = NO_RETURN
        return depth

    def joint_positions(self):
        """True joint angles (what the camera sees), rad; shape (7,)."""
        return self.handles.plant.GetPositions(self._plant_context, self.handles.arm)

    def joint_velocities(self):
        """True joint velocities, rad/s; shape (7,)."""
        return self.handles.plant.GetVelocities(self._plant_context, self.handles.arm)

    def encoder_positions(self):
        """Motor-encoder readings ``q_true + stretch``, rad; shape (7,) (Fig. 3A)."""
        return self.joint_positions() + self.stretch.delta

    def joint_torques(self):
        """Torque each joint's cable carries to move its link, N m; shape (7,).

        The inverse dynamics of the links at the current state and the commanded acceleration,
        ``tau = M(q) a_cmd + C(q, v) v - tau_g(q)``, with ``a_cmd`` the second difference of
        the commands: the load the cable transmits along the commanded motion and against
        gravity. This (not :meth:`actuator_torques`) drives the stretch, because the PD
        response to a stretch update would feed back into the stretch within a frame and
        destabilise the loop; the two agree but for the servo's transients.
        """
        plant, context = self.handles.plant, self._plant_context
        plant.CalcForceElementsContribution(context, self._forces)  # gravity
        torques = plant.CalcInverseDynamics(context, self._command_acceleration, self._forces)
        return plant.GetVelocitiesFromArray(self.handles.arm, torques)

    def actuator_torques(self):
        """Net actuator torques (PD plus feed-forward, after effort limits), N m; shape (7,)."""
        port = self.handles.plant.get_net_actuation_output_port(self.handles.arm)
        return port.Eval(self._plant_context)

    def is_clear(self, configurations):
        """Which configurations keep the arm off the table and out of the base column.

        Parameters
        ----------
        configurations : ndarray of shape (n, 7)
            Joint angles, rad.

        Returns
        -------
        ndarray of bool, shape (n,)
            True where the elbow, the wrist and the finger tips are ``table_clearance`` above
            the table top and outside the column around joint 1.
        """
        plant, context = self.handles.plant, self._check_context
        radius, height = _BASE_COLUMN
        clear = np.ones(len(configurations), dtype=bool)
        for index, q in enumerate(configurations):
            plant.SetPositions(context, self.handles.arm, q)
            p_WP = np.array(
                [frame.CalcPoseInWorld(context) @ p_LP for frame, p_LP in self._check_frames]
            )
            above = p_WP[:, 2] >= _TABLE_TOP_Z + self.params.table_clearance
            outside_column = (np.hypot(p_WP[:, 0], p_WP[:, 1]) >= radius) | (p_WP[:, 2] >= height)
            clear[index] = np.all(above & outside_column)
        return clear

    # ------------------------------------------------------------------- control
    def _as_command(self, value, name):
        command = np.array(value, dtype=float)
        if command.shape != (N_JOINTS,) or not np.all(np.isfinite(command)):
            raise ValueError(f"{name} must be 7 finite joint angles (rad), got {value!r}")
        return command

    def _gravity_torques(self):
        """tau_g = -g(q): the feed-forward that holds the arm against gravity, N m."""
        plant = self.handles.plant
        generalized = -plant.CalcGravityGeneralizedForces(self._plant_context)
        return plant.GetVelocitiesFromArray(self.handles.arm, generalized)

    def _set_targets(self, start, end):
        """Ramp the PD set point from ``start`` to ``end`` over the next frame; gravity FF."""
        handles, now = self.handles, self._root_context.get_time()
        times = [now, now + 1.0 / self.params.frame_rate]
        handles.desired_state_source.UpdateTrajectory(_hold(times, start, end))
        feedforward = handles.feedforward_source
        feedforward_context = feedforward.GetMyMutableContextFromRoot(self._root_context)
        feedforward.get_mutable_source_value(feedforward_context).set_value(self._gravity_torques())

    def _advance(self, duration):
        self._check_finite()
        try:
            self._simulator.AdvanceTo(self._root_context.get_time() + duration)
        except RuntimeError as error:
            raise SimulationDiverged(self._where(f"Drake failed: {error}")) from error
        self._check_finite()

    # ------------------------------------------------------------ divergence checks
    def _where(self, reason):
        return f"WAM world diverged (seed={self.params.seed}, frame={self.frame}): {reason}"

    def _check_finite(self):
        check_finite_state(self.handles.plant, self._plant_context, self._where)

    def _check_state(self):
        params, q, v = self.params, self.joint_positions(), self.joint_velocities()
        margin = params.joint_limit_margin
        beyond = (q < np.subtract(POSITION_LOWER, margin)) | (q > np.add(POSITION_UPPER, margin))
        if beyond.any():
            joints = np.flatnonzero(beyond) + 1
            raise SimulationDiverged(self._where(f"joints {joints} beyond their limits: q={q}"))
        too_fast = np.abs(v) > params.max_velocity_factor * np.array(VELOCITY_LIMITS)
        if too_fast.any():
            joints = np.flatnonzero(too_fast) + 1
            raise SimulationDiverged(self._where(f"joints {joints} too fast: v={v}"))
        saturated = np.abs(self.actuator_torques()) >= _SATURATION * self.effort_limits
        self._saturated_frames = np.where(saturated, self._saturated_frames + 1, 0)
        if self._saturated_frames.max() > params.max_saturated_frames:
            joints = np.flatnonzero(self._saturated_frames > params.max_saturated_frames) + 1
            raise SimulationDiverged(
                self._where(
                    f"joints {joints} at their effort limits for more than"
                    f" max_saturated_frames={params.max_saturated_frames} frames"
                )
            )


# Arrays of one babbling chunk: name -> (dtype, per-frame shape or None for (7,)).
CHUNK_ARRAYS = (
    "frame_index",
    "time",
    "actions",
    "observations",
    "joint_positions",
    "encoder_positions",
    "encoder_errors",
    "joint_velocities",
    "joint_torques",
    "actuator_torques",
)


def chunk_rng(seed, start_frame):
    """The Generator of the chunk starting at ``start_frame``: stream ``(seed, start_frame)``.

    The same stream as ``psrcore.utils.make_rng(seed, start_frame)``: independent streams for
    different chunks of one seed.
    """
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(start_frame)]))


def simulate_babbling(params, n_frames, progress=None, start_frame=0):
    """Record ``n_frames`` of motor babbling (paper 001, Sec. V-B.1) as one chunk.

    Chunks are independent episodes, so a long trace (the paper's 30,000 frames) is generated
    as parallel jobs of e.g. 1,000 frames each, frames ``[start_frame, start_frame +
    n_frames)``. A chunk draws everything from the one Generator ``chunk_rng(params.seed,
    start_frame)``: a clear start configuration, at rest, then ``params.warmup_frames`` of
    babbling that are not recorded (the arm is moving and the play operator is on a branch when
    recording starts), then the recorded frames. Chunk boundaries are therefore not continuous
    in state; a learner should treat each chunk as its own trajectory. Same params and
    ``start_frame`` give the same chunk, bit for bit. Warm-up frames are numbered from
    ``start_frame - warmup_frames`` in error messages. Memory is bounded by the chunk: 1,000
    frames at 160 x 120 hold 77 MB of float32 depth (38 MB as :func:`storage_arrays`).

    Parameters
    ----------
    params : WamParams
    n_frames : int
        Frames to record, >= 1.
    progress : callable, optional
        Called as ``progress(frame, n_frames)`` after each recorded frame (1-based).
    start_frame : int
        Global index of the chunk's first frame, >= 0.

    Returns
    -------
    dict of str to ndarray
        ``T = n_frames``, ``P = image_height * image_width`` (row-major images):

        - ``frame_index`` int64 (T,): ``start_frame + t``.
        - ``time`` float64 (T,): simulated time at the end of each frame, s.
        - ``actions`` float64 (T, 7): commanded joint positions, rad (what the encoders
          follow and the model sees).
        - ``observations`` float32 (T, P): depth, m; ``NO_RETURN`` (0) without a return.
        - ``joint_positions`` float64 (T, 7): true joint angles, rad (the labels).
        - ``encoder_positions`` float64 (T, 7): encoder readings, rad.
        - ``encoder_errors`` float64 (T, 7): encoder minus true angle, rad (Fig. 3A).
        - ``joint_velocities`` float64 (T, 7): true joint velocities, rad/s.
        - ``joint_torques`` float64 (T, 7): torques the cables carry, N m (they drive the
          stretch; :meth:`WamWorld.joint_torques`).
        - ``actuator_torques`` float64 (T, 7): net actuator torques (PD plus feed-forward), N m.

    Raises
    ------
    SimulationDiverged
        If any frame (warm-up included) diverges; no partial chunk is returned.
    """
    if isinstance(n_frames, bool) or not isinstance(n_frames, int | np.integer):
        raise TypeError(f"n_frames={n_frames!r} must be an int")
    if n_frames < 1:
        raise ValueError(f"n_frames={n_frames} must be >= 1")
    if not is_count(start_frame, 0):
        raise ValueError(f"start_frame={start_frame!r} must be an int >= 0")
    rng = chunk_rng(params.seed, start_frame)
    world = WamWorld(params, rng=rng)
    babbler = MotorBabbler(params, rng, world.is_clear)
    world.reset(babbler.q_start, frame=start_frame - params.warmup_frames)
    for _ in range(params.warmup_frames):
        world.step(babbler.next_command(), render=False)
    chunk = _allocate_chunk(params, n_frames)
    chunk["frame_index"][:] = start_frame + np.arange(n_frames)
    for t in range(n_frames):
        command = babbler.next_command()
        chunk["observations"][t] = world.step(command).ravel()
        chunk["time"][t] = world.plant_context.get_time()
        chunk["actions"][t] = command
        chunk["joint_positions"][t] = world.joint_positions()
        chunk["encoder_positions"][t] = world.encoder_positions()
        chunk["joint_velocities"][t] = world.joint_velocities()
        chunk["joint_torques"][t] = world.joint_torques()
        chunk["actuator_torques"][t] = world.actuator_torques()
        if progress is not None:
            progress(t + 1, n_frames)
    chunk["encoder_errors"] = chunk["encoder_positions"] - chunk["joint_positions"]
    return chunk


def _allocate_chunk(params, n_frames):
    n_pixels = params.image_height * params.image_width
    chunk = {name: np.empty((n_frames, N_JOINTS)) for name in CHUNK_ARRAYS}
    chunk["frame_index"] = np.empty(n_frames, dtype=np.int64)
    chunk["time"] = np.empty(n_frames)
    chunk["observations"] = np.empty((n_frames, n_pixels), dtype=np.float32)
    return chunk


def storage_arrays(chunk):
    """The chunk with depth as ``uint16`` millimetres, ready for ``psrcore.utils.save_npz``.

    ``observations`` (T, P) float32 m becomes ``depth_mm`` (T, P) uint16 mm (0 = no return,
    :func:`depth_to_millimetres`); the other arrays are unchanged. Halves the file size.
    """
    arrays = {name: value for name, value in chunk.items() if name != "observations"}
    arrays["depth_mm"] = depth_to_millimetres(chunk["observations"])
    return arrays
