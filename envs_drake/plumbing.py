"""Plumbing shared by the Drake worlds: model paths, one divergence error, scenario parameters.

Both worlds (``envs_drake.inhand``, ``envs_drake.wam``) are built from a typed scenario
dataclass, as Drake's ``examples/hardware_sim`` builds from its ``Scenario``: a subclass of
:class:`Scenario` that holds the plant's ``MultibodyPlantConfig`` (field ``plant``), the PD gains
and the contact parameters, so every physics constant reaches the config and ``params.json``.

Overrides come as keyword arguments, as the workflow passes a config's ``world:`` map
(``InHandParams(seed=..., **world)``). Nested fields accept plain mappings (YAML) whose keys
override the world's defaults one by one: ``plant={"time_step": 1e-3}`` keeps the world's
contact model. An unknown key fails, naming it and the valid keys.

The time step has one home, ``plant.time_step``. The flat keyword ``time_step=`` (the older
form, still used by configs and tests) sets it, and ``params.time_step`` reads it
(:func:`time_step_alias`); a ``plant`` mapping whose ``time_step`` differs from the flat one
fails (:func:`plant_config`).

:func:`params_metadata` turns a scenario into the JSON-ready dict of a sidecar; the scenario's
constructor takes that dict back (``InHandParams(**metadata)`` equals the original).
"""

import dataclasses
import json
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.framework import DiagramBuilder

MODELS_DIR = Path(__file__).resolve().parent / "models"
PLANT_CONFIG_TYPES = {field.name: field.type for field in MultibodyPlantConfig.__fields__}


class SimulationDiverged(RuntimeError):
    """A world's simulation left the physically meaningful regime.

    NaN or inf in the state, a Drake solver failure, or a world's own check (in-hand:
    penetration, lost grasp; arm: joint limits, speed, effort saturation). The message names
    the world, the seed and the step or frame.
    """


def model_path(filename):
    """Absolute path (str) of one of our model files in ``envs_drake/models/``.

    Raises
    ------
    FileNotFoundError
        If there is no such file, naming the folder.
    """
    path = MODELS_DIR / filename
    if not path.is_file():
        raise FileNotFoundError(f"no model file {filename!r} in {MODELS_DIR}")
    return str(path)


def render_in_calling_thread():
    """Have Mesa's software renderer rasterize in the thread that renders.

    Without a GPU, VTK renders through Mesa's llvmpipe, which starts one rasterizer thread per
    core and hands every image to them. For the workbench's small depth images that costs more
    than it saves (about 5 preemptions per frame at 64 x 48 against 1), and a job that
    declares one thread would run three (``snakemake --cores N`` oversubscribed). Sets
    ``LP_NUM_THREADS=0`` unless the environment already sets it; it takes effect for the
    first render context of the process, so call it before building a world that renders.
    The images are the same bit for bit (``benchmarks/bench_wam.py`` checks).
    """
    os.environ.setdefault("LP_NUM_THREADS", "0")


def check_finite_state(plant, plant_context, where):
    """Raise :class:`SimulationDiverged` (message ``where(reason)``) on NaN or inf state."""
    if not np.all(np.isfinite(plant.GetPositionsAndVelocities(plant_context))):
        raise SimulationDiverged(where("the state has NaN or inf"))


# ----------------------------------------------------------------------------- checks
def is_real(value):
    """True for a finite int or float (numpy scalars too), not a bool."""
    real_types = int | float | np.integer | np.floating
    return isinstance(value, real_types) and not isinstance(value, bool) and np.isfinite(value)


def is_reals(values, length):
    """True for a tuple, list or array of ``length`` finite numbers."""
    return (
        isinstance(values, tuple | list | np.ndarray)
        and len(values) == length
        and all(is_real(v) for v in values)
    )


def is_count(value, low, high=None):
    """True for an int (not a bool) in ``[low, high]`` (``high=None``: no upper bound)."""
    is_int = isinstance(value, int | np.integer) and not isinstance(value, bool)
    return is_int and value >= low and (high is None or value <= high)


def check(condition, name, value, expected):
    """Raise ``ValueError("<name>=<value!r> must be <expected>")`` unless ``condition``.

    ``name`` is the qualified parameter, e.g. ``"InHandParams.plant.time_step"``.
    """
    if not condition:
        raise ValueError(f"{name}={value!r} must be {expected}")


def check_keys(name, mapping, valid_keys):
    """Raise ValueError unless ``mapping`` is a mapping whose keys are all in ``valid_keys``."""
    if not isinstance(mapping, Mapping):
        raise ValueError(f"{name}={mapping!r} must be a mapping with keys {', '.join(valid_keys)}")
    unknown = [key for key in mapping if key not in valid_keys]
    if unknown:
        raise ValueError(
            f"{name} has unknown key(s) {', '.join(map(repr, unknown))};"
            f" valid keys: {', '.join(valid_keys)}"
        )


# ------------------------------------------------------------------ scenario parts
@dataclasses.dataclass(frozen=True)
class PdGains:
    """Gains of one joint's PD controller (SAP's implicit PD on the plant).

    Parameters
    ----------
    p : float
        Proportional gain, N/m or N m/rad (> 0).
    d : float
        Derivative gain, N s/m or N m s/rad (>= 0).
    """

    p: float
    d: float

    def drake(self):
        """The ``PdControllerGains`` for ``JointActuator.set_controller_gains``."""
        return PdControllerGains(p=self.p, d=self.d)


def pd_gains(name, value, defaults):
    """Validated joint -> :class:`PdGains` map: ``defaults`` overridden by ``value``.

    Parameters
    ----------
    name : str
        Qualified parameter for messages, e.g. ``"InHandParams.gains"``.
    value : mapping or None
        Joint name -> ``PdGains`` or a mapping with keys ``p`` and/or ``d`` (the others keep
        that joint's default); joints not named keep their defaults. None: ``defaults``.
    defaults : mapping of str to PdGains
        The world's gains; its keys are the valid joints.

    Returns
    -------
    dict of str to PdGains
        In the order of ``defaults``.
    """
    value = {} if value is None else value
    check_keys(name, value, tuple(defaults))
    gains = {}
    for joint, default in defaults.items():
        override = value.get(joint, {})
        if not isinstance(override, PdGains):
            check_keys(f"{name}.{joint}", override, ("p", "d"))
            override = dataclasses.replace(default, **override)
        check(is_real(override.p) and override.p > 0, f"{name}.{joint}.p", override.p, "> 0")
        check(is_real(override.d) and override.d >= 0, f"{name}.{joint}.d", override.d, ">= 0")
        gains[joint] = PdGains(p=float(override.p), d=float(override.d))
    return gains


def nested(name, value, default):
    """A frozen dataclass part: ``value`` itself, or ``default`` overridden by a mapping.

    None gives ``default``; a mapping's keys must be fields of ``type(default)``.
    """
    if value is None or isinstance(value, type(default)):
        return default if value is None else value
    check_keys(name, value, tuple(field.name for field in dataclasses.fields(default)))
    return dataclasses.replace(default, **value)


def plant_config(name, value, default, time_step=None):
    """A validated copy of a ``MultibodyPlantConfig`` (Drake checks its names on a test plant).

    Parameters
    ----------
    name : str
        Qualified parameter for messages, e.g. ``"InHandParams.plant"``.
    value : MultibodyPlantConfig, mapping or None
        The whole config, or a mapping of some of its fields over ``default``; None:
        ``default``.
    default : MultibodyPlantConfig
        The world's config.
    time_step : float, optional
        The flat ``time_step=`` keyword: replaces the time step of a ``MultibodyPlantConfig``
        (so ``dataclasses.replace(params, time_step=...)`` works) and must agree with a
        ``time_step`` key of a mapping (two values in one config are a mistake).

    Returns
    -------
    MultibodyPlantConfig
        A new object, with ``time_step`` finite and > 0.
    """
    if isinstance(value, MultibodyPlantConfig):
        value = {
            **plant_config_fields(value),
            **({} if time_step is None else {"time_step": time_step}),
        }
    value = {} if value is None else value
    check_keys(name, value, tuple(PLANT_CONFIG_TYPES))
    time_step_name = f"{name}.time_step"
    if time_step is not None:
        time_step_name = name.rsplit(".", 1)[0] + ".time_step"
        check(is_real(time_step), time_step_name, time_step, "a finite number > 0")
        given = value.get("time_step", time_step)
        check(
            given == time_step,
            f"{name}.time_step",
            given,
            f"unset or equal to {time_step_name}={time_step!r} (give one of the two)",
        )
        value = {**value, "time_step": time_step}
    config = MultibodyPlantConfig(**plant_config_fields(default))
    for key, item in value.items():
        try:
            setattr(config, key, item)
        except TypeError:
            raise ValueError(
                f"{name}.{key}={item!r} must be a {PLANT_CONFIG_TYPES[key].__name__}"
            ) from None
    check(
        is_real(config.time_step) and config.time_step > 0,
        time_step_name,
        config.time_step,
        "a finite number > 0 (a discrete plant)",
    )
    try:
        AddMultibodyPlant(config, DiagramBuilder())
    except RuntimeError as error:
        raise ValueError(f"{name}={config!r} is rejected by Drake: {error}") from None
    return config


def plant_config_fields(config):
    """The fields of a ``MultibodyPlantConfig`` as a dict (JSON-ready)."""
    return {key: getattr(config, key) for key in PLANT_CONFIG_TYPES}


def as_tuples(params, names):
    """Store list or array fields ``names`` of a frozen dataclass as tuples (from YAML/JSON)."""
    for name in names:
        value = getattr(params, name)
        if isinstance(value, list | np.ndarray):
            object.__setattr__(params, name, tuple(value))


# --------------------------------------------------------------------- scenarios
class Scenario:
    """Base of the worlds' frozen parameter dataclasses: checks, equality, JSON.

    Subclasses are ``@time_step_alias @dataclass(frozen=True, eq=False)`` with a ``plant``
    field; two scenarios are equal when their :func:`params_metadata` are.
    """

    def _check(self, condition, name, value, expected):
        check(condition, f"{type(self).__name__}.{name}", value, expected)

    def _check_positive(self, *names):
        for name in names:
            value = getattr(self, name)
            self._check(is_real(value) and value > 0, name, value, "a finite number > 0")

    def _check_non_negative(self, *names):
        for name in names:
            value = getattr(self, name)
            self._check(is_real(value) and value >= 0, name, value, "a finite number >= 0")

    @classmethod
    def check_overrides(cls, key, overrides):
        """Config ``key``'s overrides of this scenario (every field but the per-job ``seed``),
        built once so that a bad name or value raises ValueError naming ``key``."""
        fields = [name for name in cls.__dataclass_fields__ if name != "seed"]  # type: ignore[attr-defined]
        try:
            check_keys(cls.__name__, overrides, fields)
            cls(**overrides)
        except ValueError as error:
            raise ValueError(f"config key {key}: {error}") from error

    def __eq__(self, other):
        if type(other) is not type(self):
            return NotImplemented
        return params_metadata(self) == params_metadata(other)

    def __hash__(self):
        return hash(json.dumps(params_metadata(self), sort_keys=True))


def time_step_alias(cls):
    """Class decorator: ``params.time_step`` reads ``params.plant.time_step``.

    The dataclass declares ``time_step: InitVar[float | None] = None`` (the flat keyword that
    sets the plant's time step); this replaces the class attribute by the read-only property.
    """
    cls.time_step = property(
        lambda self: self.plant.time_step, doc="Discrete time step of the plant, s."
    )
    return cls


def params_metadata(params):
    """JSON-ready dict of a scenario (tuples as lists, nested parts as dicts) for a sidecar.

    The scenario's constructor takes it back: ``type(params)(**params_metadata(params))``
    equals ``params``.
    """
    return {
        field.name: _jsonable(getattr(params, field.name)) for field in dataclasses.fields(params)
    }


def _jsonable(value):
    if isinstance(value, MultibodyPlantConfig):
        return plant_config_fields(value)
    if dataclasses.is_dataclass(value):
        return {
            field.name: _jsonable(getattr(value, field.name)) for field in dataclasses.fields(value)
        }
    if isinstance(value, Mapping):
        return {key: _jsonable(item) for key, item in value.items()}
    if isinstance(value, tuple | list):
        return [_jsonable(item) for item in value]
    if isinstance(value, np.generic):
        return value.item()
    return value
