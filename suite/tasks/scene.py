"""Compile a task's MJCF scene with the task's constants written into it.

The scene files in ``models/`` carry default values so they can be viewed on their own;
the numbers that count live in the task's :class:`~suite.tasks.spec.ReachingSpec` and are
written into the compiled model here (waypoint sites ``target1``, ``target2``, ... and any
``scene_edits``), so there is one place per task to change them.
"""

from __future__ import annotations

import mujoco

from suite.tasks.arm import arm_xml
from suite.tasks.spec import ReachingSpec

ARM_JOINTS = tuple(f"joint{i}" for i in range(1, 6))  # the published 5-link arm's
TIP_SITE = "tip"
TIP_SENSOR = "tip_pos"


def _edit(spec: mujoco.MjSpec, name: str, attrs: dict) -> None:
    element = None
    for finder in (spec.geom, spec.site, spec.body):
        element = finder(name)
        if element is not None:
            break
    if element is None:
        raise KeyError(f"scene has no geom, site or body named {name!r}")
    for key, value in attrs.items():
        setattr(element, key, value)


def arm_joints(links: int) -> tuple[str, ...]:
    """Names of the joints of the ``links``-link arm, base to tip."""
    return tuple(f"joint{i}" for i in range(1, links + 1))


def _compiled_spec(task: ReachingSpec) -> mujoco.MjSpec:
    # the scene's <include file="arm.xml"/> gets the arm of the task's size, generated from
    # models/arm.xml (suite.tasks.arm); for 5 links it is the file's own model
    spec = mujoco.MjSpec.from_file(str(task.scene_path),
                                   include={"arm.xml": arm_xml(task.links).encode()})
    for k, wp in enumerate(task.waypoints, start=1):
        _edit(spec, f"target{k}", {"pos": [wp.target[0], wp.target[1], 0.0]})
    for name, attrs in task.scene_edits.items():
        _edit(spec, name, attrs)
    spec.option.timestep = task.control_timestep  # one physics step per control step
    return spec


def build_model(task: ReachingSpec) -> mujoco.MjModel:
    """A fresh ``MjModel`` of the task's scene, with its arm of ``task.links`` links and its
    constants applied.

    Compiled from the edited ``MjSpec`` directly: ``MjSpec.to_xml`` rounds numbers, which
    would move the constants by up to 1e-6.
    """
    return _compiled_spec(task).compile()


def start_state(model: mujoco.MjModel, data: mujoco.MjData,
                posture: tuple[float, ...]) -> None:
    """Put ``data`` at the start posture, at rest, with the actuators holding it.

    The scene's keyframe "start" holds the same posture for viewers; the exact value
    comes from the task's ``start_posture``.
    """
    mujoco.mj_resetData(model, data)
    data.qpos[:] = posture
    data.ctrl[:] = posture
    mujoco.mj_forward(model, data)


def contact_sensor_slices(model: mujoco.MjModel, names: tuple[str, ...]) -> list[int]:
    """sensordata addresses of the named one-dimensional "found" contact sensors."""
    return [int(model.sensor_adr[model.sensor(n).id]) for n in names]
