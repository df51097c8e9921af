"""The in-hand world's Drake diagram (paper 000, Sec. IV-A): gripper, marker and table.

:func:`build_inhand_world` loads the SDF models (``envs_drake/models/inhand_*.sdf``), adds the
palm stops, sets the contact properties of ``InHandParams.contact`` (SAP, hydroelastic pads
whose relaxation time equals the time step: ``/work/shared/notes/drake.md``), the gains and the
lift's effort limit, and wires the set point and force sources. :func:`read_dimensions` reads
back the sizes the world needs from the models, so no size is repeated in Python. Frames as in
:mod:`envs_drake.inhand`.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    CollisionFilterDeclaration,
    Cylinder,
    GeometrySet,
    ProximityProperties,
    Role,
    RoleAssign,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from envs_drake.inhand_params import ACTUATED_JOINTS
from envs_drake.plumbing import MODELS_DIR, model_path

FINGER_JOINTS = ("left_finger_slide", "right_finger_slide")
_PAD_GEOMETRIES = ("gripper::left_pad", "gripper::right_pad")
_MARKER_GEOMETRY = "marker::marker_collision"
_TABLE_GEOMETRY = "table::table_collision"
_STOP_NAMES = ("palm_stop_upper", "palm_stop_lower")  # scoped by the plant: "gripper::..."
_STOP_RADIUS = 0.004  # m, posts along y_G
_STOP_LENGTH = 0.024  # m, wider than the marker (it stays between the posts' ends)
_STOP_DISTANCE = 0.06  # m from the grasp centre: beyond the short end, within the long end


@dataclass
class InHandHandles:
    """What :func:`build_inhand_world` returns: the diagram and the parts the world drives.

    Attributes
    ----------
    diagram : pydrake.systems.framework.Diagram
    plant : pydrake.multibody.plant.MultibodyPlant
    scene_graph : pydrake.geometry.SceneGraph
    gripper, marker, table : ModelInstanceIndex
    desired_state_source : ConstantVectorSource
        Set point (q, v) of the actuated joints ``x_slider, lift, tilt``.
    applied_force_source : ConstantVectorSource
        Generalized forces: gravity compensation of the gripper and the finger squeeze.
    pad_geometry_ids : tuple of GeometryId
        Left and right pad.
    table_geometry_id, marker_geometry_id : GeometryId
    """

    diagram: object
    plant: object
    scene_graph: object
    gripper: object
    marker: object
    table: object
    desired_state_source: object
    applied_force_source: object
    pad_geometry_ids: tuple
    table_geometry_id: object
    marker_geometry_id: object


def build_inhand_world(params):
    """Build the gripper, marker and table diagram of paper 000, Sec. IV-A.

    Order: plant config -> models -> Finalize -> controllers -> Build.

    Parameters
    ----------
    params : InHandParams

    Returns
    -------
    InHandHandles
    """
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(params.plant, builder)
    parser = Parser(plant)
    gripper, marker, table = (
        parser.AddModels(model_path(f"inhand_{name}.sdf"))[0]
        for name in ("gripper", "marker", "table")
    )
    stop_ids = _add_palm_stops(plant, scene_graph, gripper, params)
    _set_contact_properties(scene_graph, plant.get_source_id(), params)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    if stop_ids:  # the stops are for the marker only
        scene_graph.collision_filter_manager().Apply(
            CollisionFilterDeclaration().ExcludeBetween(
                GeometrySet(stop_ids), GeometrySet(_geometry_id(inspector, _TABLE_GEOMETRY))
            )
        )

    for joint_name, gains in params.gains.items():
        plant.GetJointActuatorByName(joint_name, gripper).set_controller_gains(gains.drake())
    plant.GetJointActuatorByName("lift", gripper).set_effort_limit(params.push_effort_limit)
    desired_state_source = builder.AddNamedSystem(
        "gripper_desired_state", ConstantVectorSource(np.zeros(2 * len(ACTUATED_JOINTS)))
    )
    builder.Connect(
        desired_state_source.get_output_port(), plant.get_desired_state_input_port(gripper)
    )
    applied_force_source = builder.AddNamedSystem(
        "gripper_gravity_compensation_and_squeeze",
        ConstantVectorSource(np.zeros(plant.num_velocities())),
    )
    builder.Connect(
        applied_force_source.get_output_port(), plant.get_applied_generalized_force_input_port()
    )
    feedforward_source = builder.AddNamedSystem(
        "gripper_feedforward", ConstantVectorSource(np.zeros(len(ACTUATED_JOINTS)))
    )
    builder.Connect(feedforward_source.get_output_port(), plant.get_actuation_input_port(gripper))
    diagram = builder.Build()
    diagram.set_name("inhand_world")

    return InHandHandles(
        diagram=diagram,
        plant=plant,
        scene_graph=scene_graph,
        gripper=gripper,
        marker=marker,
        table=table,
        desired_state_source=desired_state_source,
        applied_force_source=applied_force_source,
        pad_geometry_ids=tuple(_geometry_id(inspector, name) for name in _PAD_GEOMETRIES),
        table_geometry_id=_geometry_id(inspector, _TABLE_GEOMETRY),
        marker_geometry_id=_geometry_id(inspector, _MARKER_GEOMETRY),
    )


def _add_palm_stops(plant, scene_graph, gripper, params):
    """Two posts on the palm that stop the marker's long end at +-``palm_stop_deg``.

    Past about +-100 deg no push reaches the table with the long end, and a push outwards
    from there would leave the marker where no push turns it back; the posts keep it inside
    the range both push directions cover. Each is a cylinder along y_G at ``_STOP_DISTANCE``
    from the grasp centre, placed where it touches the marker's side at the stop angle:
    ``phi = stop + asin((r_marker + r_stop) / d)`` from x_G towards z_G. Returns their
    geometry ids (none if ``palm_stop_deg`` is None).
    """
    if params.palm_stop_deg is None:
        return ()
    inspector = scene_graph.model_inspector()
    marker_radius = inspector.GetShape(_geometry_id(inspector, _MARKER_GEOMETRY)).radius()
    offset = np.arcsin((marker_radius + _STOP_RADIUS) / _STOP_DISTANCE)
    palm = plant.GetBodyByName("palm", gripper)
    properties = ProximityProperties()
    properties.AddProperty("material", "coulomb_friction", CoulombFriction(0.0, 0.0))
    ids = []
    for name, sign in zip(_STOP_NAMES, (1.0, -1.0), strict=True):
        phi = sign * (np.radians(params.palm_stop_deg) + offset)
        X_GS = RigidTransform(
            RotationMatrix.MakeXRotation(np.pi / 2),
            _STOP_DISTANCE * np.array([np.cos(phi), 0.0, np.sin(phi)]),
        )
        shape = Cylinder(_STOP_RADIUS, _STOP_LENGTH)
        ids.append(plant.RegisterCollisionGeometry(palm, X_GS, shape, name, properties))
    return tuple(ids)


def _set_contact_properties(scene_graph, source_id, params):
    """Replace the model files' contact values by ``params.contact`` (moduli, friction, relaxation).

    The relaxation time of every proximity geometry is the time step by default (drake.md).
    """
    contact = params.contact
    pad = (contact.pad_hydroelastic_modulus, contact.pad_friction)
    materials = {  # geometry -> (hydroelastic modulus or None if rigid, friction)
        **dict.fromkeys(_PAD_GEOMETRIES, pad),
        _MARKER_GEOMETRY: (None, contact.marker_friction),
        _TABLE_GEOMETRY: (contact.table_hydroelastic_modulus, contact.table_friction),
        **{f"gripper::{name}": (None, contact.stop_friction) for name in _STOP_NAMES},
    }
    inspector = scene_graph.model_inspector()
    for geometry_id in inspector.GetAllGeometryIds(Role.kProximity):
        properties = ProximityProperties(inspector.GetProximityProperties(geometry_id))
        properties.UpdateProperty("material", "relaxation_time", params.relaxation_time)
        modulus, friction = materials[inspector.GetName(geometry_id)]
        if modulus is not None:
            properties.UpdateProperty("hydroelastic", "hydroelastic_modulus", modulus)
        properties.UpdateProperty(
            "material", "coulomb_friction", CoulombFriction(friction, friction)
        )
        scene_graph.AssignRole(source_id, geometry_id, properties, RoleAssign.kReplace)


def _geometry_id(inspector, scoped_name):
    for geometry_id in inspector.GetAllGeometryIds(Role.kProximity):
        if inspector.GetName(geometry_id) == scoped_name:
            return geometry_id
    raise LookupError(f"no proximity geometry named {scoped_name!r} in {MODELS_DIR}")


@dataclass(frozen=True)
class Dimensions:
    """Sizes read from the model files, so the Python never repeats them."""

    X_FP: tuple  # pose of each pad box in its finger's frame
    pad_size: np.ndarray  # (x, y, z) of a pad box, m
    marker_radius: float
    marker_length: float
    table_edge_x: float
    table_top_z: float
    table_bottom_z: float


def read_dimensions(handles):
    """The :class:`Dimensions` of the built world ``handles`` (:class:`InHandHandles`)."""
    plant, inspector = handles.plant, handles.scene_graph.model_inspector()
    pad_box = inspector.GetShape(handles.pad_geometry_ids[0])
    marker_cylinder = inspector.GetShape(handles.marker_geometry_id)
    table_box = inspector.GetShape(handles.table_geometry_id)
    table_body = plant.GetBodyFromFrameId(inspector.GetFrameId(handles.table_geometry_id))
    X_WT = table_body.EvalPoseInWorld(plant.CreateDefaultContext()).multiply(
        inspector.GetPoseInFrame(handles.table_geometry_id)
    )
    return Dimensions(
        X_FP=tuple(inspector.GetPoseInFrame(pad_id) for pad_id in handles.pad_geometry_ids),
        pad_size=np.array([pad_box.width(), pad_box.depth(), pad_box.height()]),
        marker_radius=marker_cylinder.radius(),
        marker_length=marker_cylinder.length(),
        table_edge_x=X_WT.translation()[0] - table_box.width() / 2,
        table_top_z=X_WT.translation()[2] + table_box.height() / 2,
        table_bottom_z=X_WT.translation()[2] - table_box.height() / 2,
    )
