"""Scenario of the arm + depth camera world (paper 001, Sec. V) and the WAM's joint limits.

Kept apart from ``envs_drake.wam`` (the world) and ``wam_babbling``; every bad value fails
when ``WamParams`` is created, naming the field (``envs_drake.plumbing``).
"""

from dataclasses import InitVar, dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlantConfig

from envs_drake.plumbing import (
    Scenario,
    as_tuples,
    is_count,
    is_real,
    is_reals,
    plant_config,
    time_step_alias,
)

N_JOINTS = 7
JOINT_NAMES = tuple(f"wam_joint_{i}" for i in range(1, N_JOINTS + 1))
ACTUATOR_NAMES = tuple(f"wam_motor_{i}" for i in range(1, N_JOINTS + 1))
# Joint position limits of the Barrett WAM (rad), as in models/wam_arm.urdf (a test checks).
POSITION_LOWER = (-2.6, -2.0, -2.8, -0.9, -4.76, -1.6, -3.0)
POSITION_UPPER = (2.6, 2.0, 2.8, 3.1, 1.24, 1.6, 3.0)
VELOCITY_LIMITS = (2.0, 2.0, 2.5, 2.5, 3.0, 3.0, 3.0)  # rad/s, as in the URDF
_TUPLE_FIELDS = (
    "camera_position",
    "camera_target",
    "depth_range",
    "kp",
    "kd",
    "velocity_limits",
    "babbling_lower",
    "babbling_upper",
    "babbling_speed_fraction",
    "stretch_stiffness",
)


def _vector(*values):
    return tuple(float(v) for v in values)


def default_plant_config():
    """The arm's plant: SAP (its implicit PD), 1/300 s steps; the arm has no collision geometry."""
    return MultibodyPlantConfig(time_step=1.0 / 300.0, discrete_contact_approximation="sap")


@time_step_alias
@dataclass(frozen=True, eq=False)
class WamParams(Scenario):
    """Parameters of the arm + depth camera world (paper 001, Sec. V; defaults from drake.md).

    Per-joint fields are 7-tuples in joint order 1..7 (lists are stored as tuples).

    Parameters
    ----------
    seed : int
        Seed of the one Generator that draws babbling targets, speeds and stretch noise.
    plant : MultibodyPlantConfig or mapping, optional
        Config of the plant, built with ``AddMultibodyPlant``; a mapping overrides some fields of
        :func:`default_plant_config` (see ``envs_drake.plumbing``). Its time step must be <=
        half a frame. The default 1/300 s gives 10 steps per frame; against 1 ms steps it moves
        the joints by <= 2.5 mrad and the encoder error by <= 0.03 mrad over a babbling trace,
        at twice the speed.
    time_step : float, optional
        Keyword only: sets ``plant.time_step`` (the flat form of older configs). As an
        attribute, ``params.time_step`` reads ``plant.time_step``.
    frame_rate : float
        Command and camera rate, Hz (the paper's 30 frames per second).
    image_width, image_height : int
        Depth image size, pixels (default 64 x 48; the paper's Kinect gives 640 x 480, paper
        scale here is 160 x 120).
    fov_y_deg : float
        Vertical field of view, degrees (Kinect: about 43-45).
    camera_position, camera_target : 3-tuples of float
        Camera centre and the point it looks at, in W, m; the image's up is world +z.
    depth_range : 2-tuple of float
        Valid depth (near, far), m (Kinect: about 0.5-4.5). Other pixels read ``NO_RETURN``.
    kp, kd : 7-tuples of float
        PD gains per joint, N m/rad and N m s/rad (after libbarrett's WAM defaults).
    velocity_limits : 7-tuple of float
        Largest commanded joint speed, rad/s (<= the URDF's limits).
    babbling_lower, babbling_upper : 7-tuples of float
        Box in which babbling targets are drawn uniformly, rad (inside the joint limits).
    babbling_speed_fraction : 2-tuple of float
        Range of the per-move peak speed as a fraction of ``velocity_limits``, in (0, 1].
    table_clearance : float
        Elbow, wrist and finger tips stay this far above the table top on every move, m.
    stretch_stiffness : 7-tuple of float
        Cable stiffness k per joint, N m/rad (drake.md: ~50-800 reproduces Fig. 3A).
    backlash_half_width : float
        Half-width h of the play operator, rad (~2 mrad gives Fig. 3A's hysteresis).
    torque_noise_fraction : float
        Standard deviation of the relative torque noise that enters the stretch.
    warmup_frames : int
        Babbling frames simulated before a trace is recorded, so it starts mid-babbling.
    joint_limit_margin : float
        A joint further than this beyond its limit means divergence, rad.
    max_velocity_factor : float
        A joint faster than this multiple of its URDF velocity limit means divergence.
    max_saturated_frames : int
        An actuator at its effort limit for more consecutive frames means divergence.
    """

    seed: int = 0
    plant: MultibodyPlantConfig | dict | None = None
    time_step: InitVar[float | None] = None
    frame_rate: float = 30.0
    image_width: int = 64
    image_height: int = 48
    fov_y_deg: float = 45.0
    camera_position: tuple = (1.5, 0.0, 0.7)
    camera_target: tuple = (0.0, 0.0, 0.65)
    depth_range: tuple = (0.5, 4.5)
    kp: tuple = _vector(900, 2500, 600, 500, 50, 50, 8)
    kd: tuple = _vector(30, 60, 12, 12, 0.5, 0.8, 0.3)
    velocity_limits: tuple = _vector(1.0, 1.0, 1.5, 1.5, 2.0, 2.0, 2.0)
    babbling_lower: tuple = _vector(-1.3, -1.4, -2.0, -0.6, -2.5, -1.4, -2.5)
    babbling_upper: tuple = _vector(1.3, 1.4, 2.0, 2.6, 1.0, 1.4, 2.5)
    babbling_speed_fraction: tuple = (0.2, 1.0)
    table_clearance: float = 0.1
    stretch_stiffness: tuple = _vector(600, 450, 300, 400, 100, 100, 50)
    backlash_half_width: float = 2e-3
    torque_noise_fraction: float = 0.05
    warmup_frames: int = 30
    joint_limit_margin: float = 0.05
    max_velocity_factor: float = 3.0
    max_saturated_frames: int = 15

    def __post_init__(self, time_step):
        self._check(is_count(self.seed, 0), "seed", self.seed, "an int >= 0")
        plant = plant_config("WamParams.plant", self.plant, default_plant_config(), time_step)
        object.__setattr__(self, "plant", plant)
        as_tuples(self, _TUPLE_FIELDS)
        self._check_positive("frame_rate", "table_clearance", "joint_limit_margin")
        self._check_non_negative("backlash_half_width", "torque_noise_fraction")
        self._check(
            self.time_step <= 0.5 / self.frame_rate,
            "time_step",
            self.time_step,
            f"<= half a frame (0.5 / frame_rate = {0.5 / self.frame_rate:.4g} s)",
        )
        for name in ("image_width", "image_height"):
            self._check(
                is_count(getattr(self, name), 8, 1280), name, getattr(self, name), "in [8, 1280]"
            )
        self._check(
            is_real(self.fov_y_deg) and 10 <= self.fov_y_deg <= 120,
            "fov_y_deg",
            self.fov_y_deg,
            "in [10, 120] degrees",
        )
        self._check(
            is_count(self.warmup_frames, 0), "warmup_frames", self.warmup_frames, "an int >= 0"
        )
        self._check(
            is_count(self.max_saturated_frames, 1),
            "max_saturated_frames",
            self.max_saturated_frames,
            "an int >= 1",
        )
        self._check(
            is_real(self.max_velocity_factor) and self.max_velocity_factor > 1,
            "max_velocity_factor",
            self.max_velocity_factor,
            "a finite number > 1",
        )
        self._check_camera()
        self._check_joint_vectors()

    def _check_camera(self):
        for name in ("camera_position", "camera_target"):
            self._check(
                is_reals(getattr(self, name), 3), name, getattr(self, name), "3 finite numbers"
            )
        distance = np.linalg.norm(np.subtract(self.camera_target, self.camera_position))
        self._check(
            distance > 0.1, "camera_target", self.camera_target, "> 0.1 m from camera_position"
        )
        near_far = self.depth_range
        self._check(
            is_reals(near_far, 2) and 0 < near_far[0] < near_far[1],
            "depth_range",
            near_far,
            "(near, far) with 0 < near < far, m",
        )
        fraction = self.babbling_speed_fraction
        self._check(
            is_reals(fraction, 2) and 0 < fraction[0] <= fraction[1] <= 1,
            "babbling_speed_fraction",
            fraction,
            "(low, high) with 0 < low <= high <= 1",
        )

    def _check_joint_vectors(self):
        for name in ("kp", "kd", "stretch_stiffness"):
            value = getattr(self, name)
            self._check(
                is_reals(value, N_JOINTS) and min(value) > 0, name, value, "7 finite numbers > 0"
            )
        limits = self.velocity_limits
        self._check(
            is_reals(limits, N_JOINTS)
            and np.all((0 < np.array(limits)) & (np.array(limits) <= VELOCITY_LIMITS)),
            "velocity_limits",
            limits,
            f"7 numbers in (0, {VELOCITY_LIMITS}] rad/s",
        )
        for name in ("babbling_lower", "babbling_upper"):
            value = getattr(self, name)
            inside = is_reals(value, N_JOINTS) and np.all(
                (np.array(POSITION_LOWER) <= value) & (np.asarray(value) <= POSITION_UPPER)
            )
            self._check(
                inside,
                name,
                value,
                f"7 angles within the joint limits {POSITION_LOWER}..{POSITION_UPPER} rad",
            )
        self._check(
            np.all(np.less(self.babbling_lower, self.babbling_upper)),
            "babbling_upper",
            self.babbling_upper,
            "> babbling_lower per joint",
        )
