"""The worlds' shared plumbing: one SimulationDiverged, typed scenarios, overrides, JSON."""

import dataclasses
import json

import numpy as np
import pytest

pytest.importorskip("pydrake")

from pydrake.geometry import Role  # noqa: E402  (after the importorskip)
from pydrake.multibody.plant import ContactModel, MultibodyPlantConfig  # noqa: E402

from envs_drake import inhand, plumbing, wam  # noqa: E402
from envs_drake.inhand import InHandParams, InHandWorld, build_inhand_world  # noqa: E402
from envs_drake.wam import WamParams, build_wam_world  # noqa: E402

pytestmark = pytest.mark.drake

FAST = {"time_step": 4e-3, "initial_settle_time": 0.1}
SMALL_IMAGE = {"image_width": 16, "image_height": 12}


def test_both_worlds_raise_the_one_simulation_diverged():
    assert inhand.SimulationDiverged is plumbing.SimulationDiverged
    assert wam.SimulationDiverged is plumbing.SimulationDiverged
    assert issubclass(plumbing.SimulationDiverged, RuntimeError)


def test_model_path_names_the_models_folder():
    assert plumbing.model_path("wam_arm.urdf").endswith("models/wam_arm.urdf")
    with pytest.raises(FileNotFoundError, match="no model file 'nothing.sdf' in .*models"):
        plumbing.model_path("nothing.sdf")


def test_nested_overrides_reach_the_built_plant():
    params = InHandParams(
        plant={"time_step": 4e-3},
        gains={"lift": {"p": 900.0}},
        contact={"pad_friction": 0.7, "table_hydroelastic_modulus": 4e6},
    )
    handles = build_inhand_world(params)
    plant = handles.plant
    assert plant.time_step() == 4e-3 == params.time_step
    assert plant.get_contact_model() == ContactModel.kHydroelasticWithFallback  # world default
    lift = plant.GetJointActuatorByName("lift", handles.gripper).get_controller_gains()
    assert (lift.p, lift.d) == (900.0, 40.0)  # d keeps its default
    inspector = handles.scene_graph.model_inspector()
    pad = inspector.GetProximityProperties(handles.pad_geometry_ids[0])
    table = inspector.GetProximityProperties(handles.table_geometry_id)
    assert pad.GetProperty("material", "coulomb_friction").static_friction() == 0.7
    assert table.GetProperty("hydroelastic", "hydroelastic_modulus") == 4e6
    for geometry_id in inspector.GetAllGeometryIds(Role.kProximity):
        relaxation = inspector.GetProximityProperties(geometry_id).GetProperty(
            "material", "relaxation_time"
        )
        assert relaxation == 4e-3  # the time step by default

    arm = build_wam_world(WamParams(plant={"time_step": 1e-3}, **SMALL_IMAGE)).plant
    assert arm.time_step() == 1e-3


def test_contact_parameters_change_the_simulation():
    default = InHandWorld(InHandParams(seed=1, **FAST)).observe()
    stiffer = InHandWorld(
        InHandParams(seed=1, contact={"pad_hydroelastic_modulus": 1e6}, **FAST)
    ).observe()
    assert not np.allclose(default, stiffer)


def test_flat_time_step_is_the_plant_time_step():
    flat, nested = InHandParams(time_step=4e-3), InHandParams(plant={"time_step": 4e-3})
    assert flat == nested and flat.plant.time_step == 4e-3
    assert dataclasses.replace(flat, time_step=1e-3).time_step == 1e-3
    assert WamParams(time_step=1e-3) == WamParams(plant={"time_step": 1e-3})
    config = MultibodyPlantConfig(time_step=1e-3, discrete_contact_approximation="lagged")
    assert InHandParams(plant=config).plant.discrete_contact_approximation == "lagged"
    with pytest.raises(ValueError, match=r"InHandParams.plant.time_step=0.002 must be unset"):
        InHandParams(time_step=1e-3, plant={"time_step": 2e-3})


@pytest.mark.parametrize(
    ("params_class", "override", "bad_key", "valid_keys"),
    [
        (InHandParams, {"plant": {"timestep": 1e-3}}, "InHandParams.plant", "time_step"),
        (InHandParams, {"gains": {"elbow": {"p": 1.0}}}, "InHandParams.gains", "x_slider, lift"),
        (InHandParams, {"gains": {"lift": {"kp": 1.0}}}, "InHandParams.gains.lift", "p, d"),
        (InHandParams, {"contact": {"mu": 0.5}}, "InHandParams.contact", "pad_friction"),
        (WamParams, {"plant": {"dt": 1e-3}}, "WamParams.plant", "contact_model"),
    ],
)
def test_unknown_nested_key_names_the_valid_keys(params_class, override, bad_key, valid_keys):
    with pytest.raises(
        ValueError, match=f"{bad_key} has unknown key.*; valid keys: .*{valid_keys}"
    ):
        params_class(**override)


@pytest.mark.parametrize(
    ("override", "match"),
    [
        ({"plant": {"contact_model": "soft"}}, r"InHandParams.plant=.*rejected by Drake"),
        ({"plant": {"time_step": "fast"}}, r"InHandParams.plant.time_step='fast' must be a float"),
        ({"plant": {"time_step": 0.0}}, r"InHandParams.plant.time_step=0.0 must be"),
        ({"plant": 2e-3}, r"InHandParams.plant=0.002 must be a mapping"),
        ({"gains": {"tilt": {"d": -1.0}}}, r"InHandParams.gains.tilt.d=-1.0 must be >= 0"),
        ({"contact": {"relaxation_time": 0.0}}, r"InHandParams.contact.relaxation_time=0.0"),
        ({"contact": {"table_friction": -0.1}}, r"InHandParams.contact.table_friction=-0.1"),
    ],
)
def test_bad_nested_values_name_the_parameter(override, match):
    with pytest.raises(ValueError, match=match):
        InHandParams(**override)


@pytest.mark.parametrize(
    "params",
    [
        InHandParams(seed=4, gains={"tilt": {"p": 150.0}}, contact={"relaxation_time": 1e-3}),
        WamParams(seed=2, time_step=1e-3, kp=[900.0, 2500, 600, 500, 50, 50, 8], **SMALL_IMAGE),
    ],
)
def test_params_round_trip_through_json(params):
    metadata = json.loads(json.dumps(plumbing.params_metadata(params)))
    assert metadata["plant"]["time_step"] == params.time_step
    again = type(params)(**metadata)
    assert again == params and hash(again) == hash(params)
    assert plumbing.params_metadata(again) == metadata
    assert type(params)(**{**metadata, "seed": 99}) != params


def test_renderer_rasterizes_in_the_calling_thread_unless_told_otherwise(monkeypatch):
    monkeypatch.delenv("LP_NUM_THREADS", raising=False)
    build_wam_world(WamParams(seed=0, **SMALL_IMAGE))
    assert plumbing.os.environ["LP_NUM_THREADS"] == "0"
    monkeypatch.setenv("LP_NUM_THREADS", "3")
    plumbing.render_in_calling_thread()
    assert plumbing.os.environ["LP_NUM_THREADS"] == "3"  # the user's setting wins
