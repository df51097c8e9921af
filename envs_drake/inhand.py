"""In-hand manipulation world of paper 000: a marker pen turned in a parallel-jaw grasp.

This module runs the world (:class:`InHandWorld`: the push actions, observations and labels)
and records exploration data (:func:`simulate_episodes`); the diagram is built in
:mod:`envs_drake.inhand_builder` and the haptic sensing is :mod:`envs_drake.inhand_sensing`.

Paper 000, Sec. IV-A: a one-DoF parallel-jaw gripper holds a marker pen; six actions put the
gripper at one of three angles (Fig. 2(a)) and move it vertically towards a table edge until
contact, a little further, then back, which turns the marker in the grasp (actions 1-3
downwards, one way; actions 4-6 upwards, the other way). Back at the start the pressure arrays
on the fingertips give the haptic observation, 2nd-order image moments per pad, and a camera
gives the marker angle (here: the plant state plus Gaussian noise).

Frames (monogram notation): W world (table top at z = 0, edge along y at x = 0, table towards
+x), G the gripper's grasp centre (link ``palm``: x to the fingertips, fingers close along y),
M the marker (origin at its centre, z along its axis), F a finger, P a pad box.

The contact model follows ``/work/shared/notes/drake.md``: SAP with hydroelastic pads whose
relaxation time equals the time step; the squeeze is a constant force on each finger and the
push is capped by the lift actuator's effort limit on top of gravity compensation.
"""

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator

from envs_drake.inhand_builder import (
    FINGER_JOINTS,
    InHandHandles,
    build_inhand_world,
    read_dimensions,
)
from envs_drake.inhand_params import ACTUATED_JOINTS, InHandContact, InHandParams
from envs_drake.inhand_sensing import MOMENT_NAMES, N_PADS, bin_surface, image_moments
from envs_drake.plumbing import SimulationDiverged, check_finite_state, params_metadata
from psrcore.data import Trajectory

__all__ = [
    "MOMENT_NAMES",
    "N_ACTIONS",
    "N_PADS",
    "InHandContact",
    "InHandHandles",
    "InHandParams",
    "InHandWorld",
    "SimulationDiverged",
    "build_inhand_world",
    "image_moments",
    "params_metadata",
    "simulate_episodes",
]

N_ACTIONS = 6
_AXIS_SAMPLES = 65  # points along the marker axis when clearing the table edge


def _R_GM_from_angle(angle):
    """Marker orientation whose axis z_M is at ``angle`` (rad) from x_G towards z_G."""
    # A rotation by beta about +y maps z to (sin beta, 0, cos beta); beta = pi/2 - angle.
    return RotationMatrix.MakeYRotation(np.pi / 2 - angle)


def _wrap_degrees(angle_deg):
    """Wrap to (-180, 180]."""
    return 180.0 - (180.0 - angle_deg) % 360.0


class InHandWorld:
    """The six push actions of paper 000 (Fig. 2(a)) with haptic observations and angle labels.

    Actions ``0, 1, 2`` push downwards at the tilts ``tilt_angles_deg[0..2]`` and turn the
    marker to larger angles (counter-clockwise seen from -y); actions ``3, 4, 5`` push upwards
    and turn it back (the paper's actions 1-3 and 4-6). Before each action the gripper is placed
    kinematically at its start pose with the marker's pose in the hand kept (drake.md), and by
    default it carries the marker kinematically wherever it cannot touch the table
    (``InHandParams.kinematic_carry``).

    Parameters
    ----------
    params : InHandParams
    rng : numpy.random.Generator, optional
        The one source of randomness (initial angle, label noise); default
        ``numpy.random.default_rng(params.seed)``.

    Attributes
    ----------
    handles : InHandHandles
    rng : numpy.random.Generator
    step_count : int
        Actions taken since the last :meth:`reset`.
    """

    n_actions = N_ACTIONS
    n_features = N_PADS * len(MOMENT_NAMES)

    def __init__(self, params, rng=None):
        self.params = params
        self.rng = np.random.default_rng(params.seed) if rng is None else rng
        self.handles = build_inhand_world(params)
        self._dimensions = read_dimensions(self.handles)
        plant, gripper = self.handles.plant, self.handles.gripper
        self._simulator = Simulator(self.handles.diagram)
        self._root_context = self._simulator.get_mutable_context()
        self._plant_context = plant.GetMyMutableContextFromRoot(self._root_context)
        self._joints = {
            name: plant.GetJointByName(name, gripper) for name in ACTUATED_JOINTS + FINGER_JOINTS
        }
        self._palm = plant.GetBodyByName("palm", gripper)
        self._fingers = tuple(
            plant.GetBodyByName(n, gripper) for n in ("left_finger", "right_finger")
        )
        self._marker_body = plant.GetBodyByName("marker", self.handles.marker)
        self._set_point = np.zeros(len(ACTUATED_JOINTS))
        self._simulator.Initialize()
        self.step_count = 0
        self.reset()

    # ----------------------------------------------------------------- public interface
    def reset(self, marker_angle_deg=None):
        """Put a marker in the grasp at ``marker_angle_deg`` (drawn from the range if None).

        Returns
        -------
        ndarray of shape (n_features,)
            The haptic observation of the settled grasp.
        """
        if marker_angle_deg is None:
            marker_angle_deg = self.rng.uniform(*self.params.initial_angle_range_deg)
        stop = self.params.palm_stop_deg
        if stop is not None and abs(marker_angle_deg) > stop:
            raise ValueError(
                f"marker_angle_deg={marker_angle_deg} must be within the palm stops, +-{stop}"
            )
        self.step_count = 0
        R_GM = _R_GM_from_angle(np.radians(marker_angle_deg))
        # the grasp point lies grasp_offset below the marker's centre along z_M
        X_GM = RigidTransform(R_GM, R_GM @ np.array([0.0, 0.0, self.params.grasp_offset]))
        for joint_name, X_FP in zip(FINGER_JOINTS, self._dimensions.X_FP, strict=True):
            inner_face = abs(X_FP.translation()[1]) - self._dimensions.pad_size[1] / 2
            q_touch = inner_face - self._dimensions.marker_radius + self.params.initial_gap
            self._joints[joint_name].set_translation(self._plant_context, q_touch)
        self._place_gripper(X_GM, self.params.neutral_height + self._dimensions.table_top_z, 0.0)
        self._run_guarded(lambda: self._hold(self.params.initial_settle_time))
        return self.observe()

    def step(self, action):
        """Take one push action; return ``(observation, label)``.

        Parameters
        ----------
        action : int in [0, 6)

        Returns
        -------
        observation : ndarray of shape (n_features,)
            Per-pad 2nd-order pressure moments (:func:`image_moments`).
        label : float
            Marker angle relative to the gripper plus Gaussian noise, degrees in (-180, 180].

        Raises
        ------
        SimulationDiverged
            On NaN, excessive penetration or a lost grasp; the message names seed and step.
        """
        if isinstance(action, bool) or not isinstance(action, int | np.integer):
            raise TypeError(f"action={action!r} must be an int")
        if not 0 <= action < N_ACTIONS:
            raise ValueError(f"action={action} must be in [0, {N_ACTIONS})")
        self.step_count += 1
        direction = -1.0 if action < 3 else 1.0
        tilt = np.radians(self.params.tilt_angles_deg[action % 3])
        self._run_guarded(lambda: self._act(tilt, direction))
        noise = self.rng.normal(0.0, self.params.label_noise_deg)
        return self.observe(), _wrap_degrees(self.marker_angle_deg() + noise)

    @property
    def plant_context(self):
        """The plant's mutable context inside the running simulation."""
        return self._plant_context

    def snapshot(self):
        """The world's physical state as one array: the simulation time (discrete updates fall
        on multiples of the time step), the plant's positions and velocities and the gripper's
        set point. :meth:`restore` puts this or another world of the same model (any plant
        settings, e.g. another time step) in it."""
        state = self.handles.plant.GetPositionsAndVelocities(self._plant_context)
        return np.concatenate([[self._root_context.get_time()], state, self._set_point])

    def restore(self, snapshot):
        """Put the world in the state of :meth:`snapshot`; the step count and ``rng`` stay."""
        plant = self.handles.plant
        n_plant = plant.num_positions() + plant.num_velocities()
        snapshot = np.asarray(snapshot, dtype=float)
        if snapshot.shape != (1 + n_plant + len(self._set_point),):
            raise ValueError(
                f"snapshot has shape {snapshot.shape}; expected "
                f"({1 + n_plant + len(self._set_point)},) from InHandWorld.snapshot()"
            )
        self._root_context.SetTime(snapshot[0])
        plant.SetPositionsAndVelocities(self._plant_context, snapshot[1 : 1 + n_plant])
        self._set_point[:] = snapshot[1 + n_plant :]
        self._command(0.0)
        self._simulator.Initialize()

    def marker_angle_deg(self):
        """True marker angle relative to the gripper: of z_M from x_G towards z_G, degrees."""
        axis_G = self._X_GM().rotation().matrix()[:, 2]
        return float(np.degrees(np.arctan2(axis_G[2], axis_G[0])))

    def observe(self):
        """Haptic features of the current state (see :func:`image_moments`)."""
        return image_moments(self.taxel_images(), self._dimensions.pad_size)

    def taxel_images(self):
        """Pressure images of both pads: the hydroelastic pressure field binned into taxels.

        The normal force of each piece of the contact surface, ``p * area`` times the cosine
        between its normal and the pad normal, goes to the taxel under it; the taxels are
        bins of the pad face, not separate geometries.

        Returns
        -------
        ndarray of shape (2, n_rows, n_columns)
            Normal force per taxel, N; rows along z_G, columns along x_G.
        """
        images = np.zeros((N_PADS, *self.params.taxel_grid_shape))
        for pad_index, surface in self._pad_contact_surfaces():
            bin_surface(
                surface, self._X_WP(pad_index), self._dimensions.pad_size, images[pad_index]
            )
        return images

    def pad_normal_forces(self):
        """Drake's total contact force on each pad along the pad normal, N; shape (2,).

        The cross-check of :meth:`taxel_images`: ``taxel_images().sum(axis=(1, 2))`` agrees.
        """
        contact_results = self._contact_results()
        forces = np.zeros(N_PADS)
        for index in range(contact_results.num_hydroelastic_contacts()):
            info = contact_results.hydroelastic_contact_info(index)
            surface = info.contact_surface()
            for pad_index, pad_id in enumerate(self.handles.pad_geometry_ids):
                if pad_id in (surface.id_M(), surface.id_N()):
                    y_W = self._X_WP(pad_index).rotation().matrix()[:, 1]
                    forces[pad_index] += abs(info.F_Ac_W().translational() @ y_W)
        return forces

    # ------------------------------------------------------------- contact and taxels
    def _contact_results(self):
        return self.handles.plant.get_contact_results_output_port().Eval(self._plant_context)

    def _pad_contact_surfaces(self):
        contact_results = self._contact_results()
        for index in range(contact_results.num_hydroelastic_contacts()):
            surface = contact_results.hydroelastic_contact_info(index).contact_surface()
            for pad_index, pad_id in enumerate(self.handles.pad_geometry_ids):
                if pad_id in (surface.id_M(), surface.id_N()):
                    yield pad_index, surface

    def _X_WP(self, pad_index):
        X_WF = self._fingers[pad_index].EvalPoseInWorld(self._plant_context)
        return X_WF @ self._dimensions.X_FP[pad_index]

    def _table_contact_force(self):
        """Magnitude of the marker-table contact force, N (hydroelastic or point fallback)."""
        contact_results = self._contact_results()
        pair = {self.handles.table_geometry_id, self.handles.marker_geometry_id}
        force = 0.0
        for index in range(contact_results.num_hydroelastic_contacts()):
            info = contact_results.hydroelastic_contact_info(index)
            if {info.contact_surface().id_M(), info.contact_surface().id_N()} == pair:
                force += np.linalg.norm(info.F_Ac_W().translational())
        for index in range(contact_results.num_point_pair_contacts()):
            info = contact_results.point_pair_contact_info(index)
            if {info.point_pair().id_A, info.point_pair().id_B} == pair:
                force += np.linalg.norm(info.contact_force())
        return force

    # ----------------------------------------------------------------- kinematics
    def _X_GM(self):
        X_WG = self._palm.EvalPoseInWorld(self._plant_context)
        return X_WG.inverse() @ self._marker_body.EvalPoseInWorld(self._plant_context)

    def _place_gripper(self, X_GM, lift_height, tilt):
        """Kinematic re-placement: gripper at (x, z, tilt), marker kept in the hand, at rest."""
        plant, context = self.handles.plant, self._plant_context
        slider_position = self._dimensions.table_edge_x - self.params.edge_clearance
        self._set_point[:] = [slider_position, lift_height, tilt]
        self._joints["x_slider"].set_translation(context, self._set_point[0])
        self._joints["lift"].set_translation(context, lift_height)
        self._joints["tilt"].set_angle(context, tilt)
        X_WG = self._palm.EvalPoseInWorld(context)
        plant.SetFreeBodyPose(context, self._marker_body, X_WG @ X_GM)
        plant.SetVelocities(context, np.zeros(plant.num_velocities()))
        self._command(0.0)
        self._apply_gravity_compensation_and_squeeze()

    def _start_height(self, X_GM, tilt, direction):
        """Lift height at which the marker clears the table by ``approach_clearance``.

        Downwards (``direction < 0``) the lowest point of the marker beyond the edge sits that
        far above the table top; upwards its highest point that far below the table bottom.
        """
        dims, params = self._dimensions, self.params
        p_WA, beyond_edge = self._marker_axis_beyond_edge(X_GM, tilt)
        clearance = params.approach_clearance + dims.marker_radius
        if direction < 0:
            lowest = p_WA[2, beyond_edge].min() if beyond_edge.any() else 0.0
            return dims.table_top_z + clearance - lowest
        highest = p_WA[2, beyond_edge].max() if beyond_edge.any() else 0.0
        return dims.table_bottom_z - clearance - highest

    def _marker_axis_beyond_edge(self, X_GM, tilt):
        """Points along the marker axis in W with the gripper at ``tilt``, shape (3, n), and
        which of them lie within a marker radius of the table edge or beyond it (the only
        points a vertical push can bring onto the table)."""
        dims, params = self._dimensions, self.params
        s = np.linspace(-dims.marker_length / 2, dims.marker_length / 2, _AXIS_SAMPLES)
        p_GA = X_GM.translation()[:, None] + np.outer(X_GM.rotation().matrix()[:, 2], s)
        R_WG = RotationMatrix.MakeYRotation(-tilt)  # the tilt joint turns about -y
        p_WA = R_WG.matrix() @ p_GA + [[dims.table_edge_x - params.edge_clearance], [0], [0]]
        return p_WA, p_WA[0] >= dims.table_edge_x - dims.marker_radius

    # ------------------------------------------------------------------- control
    def _command(self, lift_velocity):
        desired_state = np.concatenate([self._set_point, [0.0, lift_velocity, 0.0]])
        source = self.handles.desired_state_source
        source_context = source.GetMyMutableContextFromRoot(self._root_context)
        source.get_mutable_source_value(source_context).set_value(desired_state)

    def _apply_gravity_compensation_and_squeeze(self):
        plant, context = self.handles.plant, self._plant_context
        generalized_force = -plant.CalcGravityGeneralizedForces(context)
        marker_dofs = plant.GetVelocitiesFromArray(
            self.handles.marker, np.arange(plant.num_velocities())
        ).astype(int)
        generalized_force[marker_dofs] = 0.0
        for joint_name in FINGER_JOINTS:
            generalized_force[self._joints[joint_name].velocity_start()] = self.params.squeeze_force
        source = self.handles.applied_force_source
        source_context = source.GetMyMutableContextFromRoot(self._root_context)
        source.get_mutable_source_value(source_context).set_value(generalized_force)

    def _act(self, tilt, direction):
        X_GM = self._X_GM()
        self._place_gripper(X_GM, self._start_height(X_GM, tilt, direction), tilt)
        self._hold(self.params.settle_time)
        self._push(direction, tilt)

    def _push(self, direction, tilt):
        """Move until contact, ``overshoot`` further, dwell, return, settle (Sec. IV-A).

        With ``params.kinematic_carry`` the gripper carries the marker kinematically wherever
        it cannot touch the table: the return is simulated only while the marker touches the
        table and ends in a re-placement at the start height (:meth:`_place_gripper`, the
        marker's pose in the hand kept), and a push with no part of the marker beyond the edge
        is not simulated at all.
        """
        params = self.params
        lift_start = self._set_point[1]
        can_reach = self._marker_axis_beyond_edge(self._X_GM(), tilt)[1].any()
        touched = False
        if can_reach or not params.kinematic_carry:
            touched = self._drive_lift(lift_start + direction * params.max_stroke, self._touching)
        if touched:
            lift_at_contact = self._joints["lift"].get_translation(self._plant_context)
            self._drive_lift(lift_at_contact + direction * params.overshoot)
            self._hold(params.dwell_time)
        if not params.kinematic_carry:
            self._drive_lift(lift_start)
        elif self._drive_lift(lift_start, self._released):
            self._place_gripper(self._X_GM(), lift_start, tilt)
        self._hold(params.settle_time)

    def _touching(self):
        return self._table_contact_force() > self.params.contact_force_threshold

    def _released(self):
        return self._table_contact_force() == 0.0

    def _drive_lift(self, target, until=None):
        """Ramp the lift set point to ``target`` at ``push_speed``; True if ``until()`` stopped it.

        ``until`` is checked before the ramp and after each ``control_period``.
        """
        params = self.params
        increment = params.push_speed * params.control_period
        if until is not None and until():
            return True
        while abs(target - self._set_point[1]) > 1e-9:
            change = np.clip(target - self._set_point[1], -increment, increment)
            self._set_point[1] += change
            self._command(change / params.control_period)
            self._advance(params.control_period)
            if until is not None and until():
                return True
        return False

    def _hold(self, duration):
        self._command(0.0)
        self._advance(duration)

    def _advance(self, duration):
        self._simulator.AdvanceTo(self._root_context.get_time() + duration)
        self._check_finite()

    def _check_finite(self):
        check_finite_state(self.handles.plant, self._plant_context, self._where)

    # ------------------------------------------------------------ divergence checks
    def _where(self, reason):
        return f"in-hand world diverged (seed={self.params.seed}, step={self.step_count}): {reason}"

    def _run_guarded(self, run):
        """Run a motion, then check the state; Drake's solver errors become SimulationDiverged."""
        self._check_finite()
        try:
            run()
        except SimulationDiverged:
            raise
        except RuntimeError as error:
            raise SimulationDiverged(self._where(f"Drake failed: {error}")) from error
        self._check_state()

    def _check_state(self):
        reason = self._penetration_problem() or self._grasp_problem()
        if reason:
            raise SimulationDiverged(self._where(reason))

    def _penetration_problem(self):
        query_object = self.handles.plant.get_geometry_query_input_port().Eval(self._plant_context)
        depths = [pair.depth for pair in query_object.ComputePointPairPenetration()]
        if depths and max(depths) > self.params.max_penetration:
            return (
                f"penetration {max(depths) * 1e3:.2f} mm exceeds"
                f" max_penetration={self.params.max_penetration * 1e3:.2f} mm"
            )
        return None

    def _grasp_problem(self):
        X_GM = self._X_GM()
        axis_G, p_GM = X_GM.rotation().matrix()[:, 2], X_GM.translation()
        along = -p_GM @ axis_G  # where the grasp centre lies along the marker axis
        off_axis = np.linalg.norm(p_GM + along * axis_G)
        dims = self._dimensions
        if abs(along) > dims.marker_length / 2 or off_axis > dims.pad_size[2]:
            return f"lost grasp: the marker is no longer between the pads (off by {off_axis:.4f} m)"
        pad_forces = self.pad_normal_forces()
        minimum = self.params.min_grip_fraction * self.params.squeeze_force
        if pad_forces.min() < minimum:
            return f"lost grasp: pad forces {np.round(pad_forces, 3)} N below {minimum:.3f} N"
        return None


def simulate_episodes(params, n_episodes, n_actions, progress=None):
    """Exploration data: ``n_episodes`` re-grasps, each followed by ``n_actions`` random actions.

    Paper 000, Sec. IV-A records random pushes. In this world (as on the robot) pushes turn
    the marker more when the table touches it close to the grasp, so a random walk drifts
    away from 0 degrees towards one of the two stops near +-95 (pointing up or down) and
    seldom crosses back; one long trace covers one side only. Each episode therefore starts
    from a fresh placement at an angle drawn uniformly from ``params.initial_angle_range_deg``
    (an operator re-grasping the pen), so the episodes together cover the whole range.

    One Generator seeded by ``params.seed`` draws the initial angles, the actions and the
    label noise; Drake itself is deterministic, so the same params give the same episodes.

    Parameters
    ----------
    params : InHandParams
    n_episodes : int
        Number of placements, >= 1.
    n_actions : int
        Random actions after each placement, >= 1.
    progress : callable, optional
        Called as ``progress(step, n_episodes * n_actions)`` after each action.

    Returns
    -------
    list of psrcore.data.Trajectory
        Per episode ``actions`` (n_actions,), ``observations`` (n_actions, 6) pressure moments
        and ``labels`` (n_actions,) noisy marker angles in degrees.

    Raises
    ------
    SimulationDiverged
        If any step diverges; no partial data is returned.
    """
    for name, value in (("n_episodes", n_episodes), ("n_actions", n_actions)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise TypeError(f"{name}={value!r} must be an int")
        if value < 1:
            raise ValueError(f"{name}={value} must be >= 1")
    rng = np.random.default_rng(params.seed)
    world = InHandWorld(params, rng=rng)
    episodes, total = [], n_episodes * n_actions
    for episode in range(n_episodes):
        if episode > 0:
            world.reset()
        actions = rng.integers(N_ACTIONS, size=n_actions)
        observations = np.empty((n_actions, world.n_features))
        labels = np.empty(n_actions)
        for step, action in enumerate(actions):
            observations[step], labels[step] = world.step(int(action))
            if progress is not None:
                progress(episode * n_actions + step + 1, total)
        episodes.append(Trajectory(actions, observations, labels))
    return episodes
