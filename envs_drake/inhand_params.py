"""Scenario of the in-hand world (paper 000, Sec. IV-A): plant config, PD gains, contact, task.

Kept apart from ``envs_drake.inhand`` (the world) like ``wam_params``; every bad value fails
when ``InHandParams`` is created, naming the field (``envs_drake.plumbing``).
"""

from dataclasses import InitVar, dataclass

from pydrake.multibody.plant import MultibodyPlantConfig

from envs_drake.plumbing import (
    PdGains,
    Scenario,
    as_tuples,
    is_count,
    is_real,
    nested,
    pd_gains,
    plant_config,
    time_step_alias,
)

ACTUATED_JOINTS = ("x_slider", "lift", "tilt")


def default_plant_config():
    """The in-hand plant (drake.md): SAP, hydroelastic pads with point fallback, 2 ms steps.

    3 ms would take two thirds of the wall time and, from the same states, turns the marker
    within 0.09 deg on average (max 0.72) of a 1 ms world, against 0.05 (max 0.74) at 2 ms
    (``benchmarks/bench_inhand.py --time-steps``); but a paper-scale in-hand run at 3 ms moved
    the RBF filtering error from 6.6 [6.4, 6.8] to 8.6 [7.9, 9.3] deg, beyond the seed-to-seed
    spread (README, issue 18), so the world keeps 2 ms.
    """
    return MultibodyPlantConfig(
        time_step=2e-3,
        discrete_contact_approximation="sap",
        contact_model="hydroelastic_with_fallback",
    )


# The slider and tilt hold their set points firmly; the lift is softer and its effort limit
# (InHandParams.push_effort_limit) caps the push.
DEFAULT_GAINS = {
    "x_slider": PdGains(p=4000.0, d=200.0),
    "lift": PdGains(p=800.0, d=40.0),
    "tilt": PdGains(p=200.0, d=4.0),
}


@dataclass(frozen=True)
class InHandContact:
    """Contact parameters of the pads, the marker and the table (drake.md).

    They replace the values in the model files' proximity properties (static and dynamic
    friction alike). The marker is rigid hydroelastic, so it has no modulus.

    Parameters
    ----------
    pad_hydroelastic_modulus, table_hydroelastic_modulus : float
        Hydroelastic modulus of the compliant pads and table, Pa.
    pad_friction, marker_friction, table_friction, stop_friction : float
        Coulomb friction coefficients; a pair's coefficient combines its two geometries'.
        The palm stops (``InHandParams.palm_stop_deg``) are frictionless by default, so a
        marker pressed against one slides along it instead of levering the grasp.
    relaxation_time : float or None
        SAP's relaxation time of every contact geometry, s; None: the plant's time step (the
        default 0.1 s acts as Kelvin-Voigt damping and the pads sink for seconds).
    """

    pad_hydroelastic_modulus: float = 2e5
    table_hydroelastic_modulus: float = 5e6
    pad_friction: float = 0.8
    marker_friction: float = 0.8
    table_friction: float = 0.5
    stop_friction: float = 0.0
    relaxation_time: float | None = None


@time_step_alias
@dataclass(frozen=True, eq=False)
class InHandParams(Scenario):
    """Parameters of the in-hand world (paper 000, Sec. IV-A; defaults from drake.md).

    Nested parts (``plant``, ``gains``, ``contact``) take their object or a mapping of some of
    their fields over the defaults (see ``envs_drake.plumbing``).

    Parameters
    ----------
    seed : int
        Seed of the one Generator that draws the initial angle, label noise and actions.
    plant : MultibodyPlantConfig or mapping, optional
        Config of the plant, built with ``AddMultibodyPlant``; default
        :func:`default_plant_config` (SAP; 1-5 ms steps agree; time step <= 0.01 s).
    time_step : float, optional
        Keyword only: sets ``plant.time_step`` (the flat form of older configs). As an
        attribute, ``params.time_step`` reads ``plant.time_step``.
    gains : mapping of str to PdGains, optional
        PD gains of the actuated joints ``x_slider``, ``lift``, ``tilt`` (SAP's implicit PD);
        a joint's value may be a mapping with keys ``p``, ``d``. Default ``DEFAULT_GAINS``.
    contact : InHandContact or mapping, optional
        Moduli, friction and relaxation time of the contact geometries.
    squeeze_force : float
        Constant closing force on each finger, N.
    push_effort_limit : float
        Effort limit of the lift actuator on top of gravity compensation, N.
    push_speed : float
        Vertical speed of the gripper during a push and its return, m/s.
    approach_clearance : float
        Gap between the marker and the table at the start of a push, m.
    overshoot : float
        Distance the gripper goes on past the first marker-table contact, m. At 16 mm a push
        turns the marker by 5-25 deg between -90 and +90 (about twice the turns at 8 mm), so
        each of the paper's goals is a few pushes from the previous one.
    max_stroke : float
        Travel after which a push without contact turns back, m.
    contact_force_threshold : float
        Marker-table contact force that counts as contact, N (the paper's "change of pressure").
    dwell_time, settle_time, initial_settle_time : float
        Pause at the end of the stroke, settling after each (re-)placement and after the return,
        and the first settling of the grasp, s.
    kinematic_carry : bool
        Where the held marker cannot touch the table, move the gripper by a kinematic
        re-placement that keeps the marker's pose in the hand (as before every action,
        drake.md) instead of simulating the motion: the return of a push once the marker has
        left the table, and the whole stroke of a push with no part of the marker beyond the
        edge. A carried marker keeps its angle (Sec. IV-A: it keeps the angle after the
        return): from the same states, 300 random pushes turn it within 0.11 deg (mean 0.016)
        of simulating every motion, in about half the simulated time. False: simulate every
        motion.
    control_period : float
        Period at which the lift set point is updated and contact is checked, s.
    tilt_angles_deg : tuple of 3 floats
        Gripper angles of Fig. 2(a), degrees (positive raises the fingertips).
    edge_clearance : float
        Horizontal distance from the grasp centre to the table edge, m. Longer than the short
        end (``marker_length / 2 - grasp_offset`` plus the radius), so only the long end reaches
        the table: a push turns the marker only where the long end points over the edge, and
        the responses at +angle and at angle - 180 deg differ. At 2 cm both ends reach and the
        lever is the edge distance for either, which makes the turn map nearly symmetric under
        a half turn and the two ends indistinguishable.
    grasp_offset : float
        Distance along the marker from its centre to the grasp point, m; the long end is +z_M.
        Held off-centre, the marker pointing up (+90) and pointing down (-90) press the same
        strip into the pads but reach the table with different ends, so only the responses
        to actions tell them apart (the ambiguity of Fig. 2(b)).
    initial_gap : float
        Pad penetration when a marker is placed in the grasp, m.
    neutral_height : float
        Height of the grasp centre above the table top at a placement, m.
    taxel_grid_shape : tuple of 2 ints
        Taxel rows (along the pad's short side, z_G) and columns (long side, x_G).
    label_noise_deg : float
        Standard deviation of the Gaussian noise of the angle label, degrees.
    initial_angle_range_deg : tuple of 2 floats
        Range of the uniformly drawn initial marker angle relative to the gripper, degrees.
    palm_stop_deg : float or None
        Marker angle, degrees, at which one of two posts on the palm stops the long end
        (+-); None: no posts. Without them a marker turned past about +-100 deg stays
        there, since no push reaches the table with its long end (the one-push turn map
        of the world tests); at 90 every angle between the stops has a push that turns it
        at least 3 deg each way (towards the stop it meets: up to it).
    max_penetration : float
        Largest tolerated penetration depth of any contact pair, m.
    min_grip_fraction : float
        Each pad's normal force must stay above this fraction of ``squeeze_force``.
    """

    seed: int = 0
    plant: MultibodyPlantConfig | dict | None = None
    time_step: InitVar[float | None] = None
    gains: dict | None = None
    contact: InHandContact | dict | None = None
    squeeze_force: float = 3.0
    push_effort_limit: float = 2.0
    push_speed: float = 0.05
    approach_clearance: float = 0.004
    overshoot: float = 0.016
    max_stroke: float = 0.02
    contact_force_threshold: float = 0.05
    dwell_time: float = 0.05
    settle_time: float = 0.05
    initial_settle_time: float = 0.2
    kinematic_carry: bool = True
    control_period: float = 0.01
    tilt_angles_deg: tuple = (-45.0, 0.0, 45.0)
    edge_clearance: float = 0.035
    grasp_offset: float = 0.04
    initial_gap: float = 1e-4
    neutral_height: float = 0.1
    taxel_grid_shape: tuple = (4, 6)
    label_noise_deg: float = 1.0
    initial_angle_range_deg: tuple = (-90.0, 90.0)
    palm_stop_deg: float | None = 90.0
    max_penetration: float = 0.003
    min_grip_fraction: float = 0.2

    def __post_init__(self, time_step):
        self._check(is_count(self.seed, 0), "seed", self.seed, "an int >= 0")
        name = type(self).__name__
        parts = {
            "plant": plant_config(f"{name}.plant", self.plant, default_plant_config(), time_step),
            "gains": pd_gains(f"{name}.gains", self.gains, DEFAULT_GAINS),
            "contact": nested(f"{name}.contact", self.contact, InHandContact()),
        }
        for field_name, part in parts.items():
            object.__setattr__(self, field_name, part)
        as_tuples(self, ("tilt_angles_deg", "taxel_grid_shape", "initial_angle_range_deg"))
        self._check_positive(
            "squeeze_force",
            "push_effort_limit",
            "push_speed",
            "approach_clearance",
            "overshoot",
            "max_stroke",
            "contact_force_threshold",
            "control_period",
            "edge_clearance",
            "initial_gap",
            "neutral_height",
            "max_penetration",
        )
        self._check_non_negative(
            "dwell_time", "settle_time", "initial_settle_time", "label_noise_deg"
        )
        self._check(self.time_step <= 0.01, "time_step", self.time_step, "<= 0.01 s")
        self._check(
            self.control_period >= self.time_step,
            "control_period",
            self.control_period,
            f">= time_step={self.time_step}",
        )
        self._check(
            isinstance(self.kinematic_carry, bool),
            "kinematic_carry",
            self.kinematic_carry,
            "True or False",
        )
        self._check(self.overshoot < self.max_stroke, "overshoot", self.overshoot, "< max_stroke")
        self._check(
            0 <= self.grasp_offset < 0.05, "grasp_offset", self.grasp_offset, "in [0, 0.05) m"
        )
        self._check(
            0 < self.min_grip_fraction < 1, "min_grip_fraction", self.min_grip_fraction, "in (0, 1)"
        )
        self._check_contact()
        self._check_tuples()

    def _check_contact(self):
        contact = self.contact
        for name in ("pad_hydroelastic_modulus", "table_hydroelastic_modulus"):
            value = getattr(contact, name)
            self._check(is_real(value) and value > 0, f"contact.{name}", value, "> 0 Pa")
        for name in ("pad_friction", "marker_friction", "table_friction", "stop_friction"):
            value = getattr(contact, name)
            self._check(is_real(value) and value >= 0, f"contact.{name}", value, ">= 0")
        relaxation = contact.relaxation_time
        self._check(
            relaxation is None or (is_real(relaxation) and relaxation > 0),
            "contact.relaxation_time",
            relaxation,
            "None (the time step) or > 0 s",
        )

    def _check_tuples(self):
        tilts = self.tilt_angles_deg
        self._check(
            isinstance(tilts, tuple)
            and len(tilts) == 3
            and all(is_real(a) and abs(a) <= 80 for a in tilts),
            "tilt_angles_deg",
            tilts,
            "3 angles within +-80 degrees",
        )
        shape = self.taxel_grid_shape
        self._check(
            isinstance(shape, tuple) and len(shape) == 2 and all(is_count(n, 2) for n in shape),
            "taxel_grid_shape",
            shape,
            "2 ints >= 2 (rows, columns)",
        )
        stop = self.palm_stop_deg
        self._check(
            stop is None or (is_real(stop) and 60 <= stop <= 150),
            "palm_stop_deg",
            stop,
            "None or an angle in [60, 150] degrees",
        )
        low_high = self.initial_angle_range_deg
        self._check(
            isinstance(low_high, tuple)
            and len(low_high) == 2
            and all(is_real(a) for a in low_high)
            and low_high[0] <= low_high[1],
            "initial_angle_range_deg",
            low_high,
            "(low, high) with low <= high, degrees",
        )
        self._check(
            stop is None or max(abs(a) for a in low_high) <= stop,
            "initial_angle_range_deg",
            low_high,
            f"inside the palm stops, +-palm_stop_deg={stop}",
        )

    @property
    def relaxation_time(self):
        """The contact geometries' relaxation time, s (``contact.relaxation_time`` resolved)."""
        relaxation = self.contact.relaxation_time
        return self.time_step if relaxation is None else relaxation
