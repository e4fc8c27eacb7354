"""The arm family: planar arms of ``n`` links of one total length, generated from one template.

``models/arm.xml`` is the published 5-link arm and the template of every size: its first
link (body ``link1`` with ``joint1`` and ``link1_geom``), its first actuator, its tip site,
sensors and keyframe are the pattern that :func:`arm_xml` repeats ``n`` times, as
dm_control's swimmer builds its ``swimmer6`` and ``swimmer15`` from one segment. The
5-link arm generated from the template compiles to the model of the file itself
(tests/suite/test_arm_family.py compares every array), so the published tasks run
through the generator unchanged, bit for bit.

How the arm scales with the link length ``l = 5 / n`` m (the total length stays 5 m, so
every instance's targets stay reachable and the task is the same problem for every n):

* **Mass**: 1 kg per metre of arm (``mass = l``): the n-link arm has the mass
  distribution of the 5-link arm, so the inertia a joint at distance ``s`` from the base
  moves, ``rho (5 - s)^3 / 3`` stretched, is the same for every n.
* **Armature** (the motor's reflected inertia) scales like the link's own inertia,
  ``m l^2``: 1 kg m^2 at l = 1 m (the 5-link value), 0.125 at 0.5 m, 0.0156 at 0.25 m.
* **Stiffness per unit length**: kp, damping and force limit per joint are the 5-link
  arm's (1e4 N m/rad, 200 N m s/rad, 8000 N m) times ``1 / l``. ``n`` servos in series
  are springs in series: the tip's compliance to a load is ``sum_j r_j^2 / kp`` (``r_j``
  the lever from joint j), about ``L^3 / (3 l kp)``, so ``kp l`` constant (a beam's bending
  stiffness) keeps the arm as stiff as the 5-link arm (``sum_j r_j^2 / kp_j``: 5.5e-3
  rad m^2 / N m at 5 links, 4.5e-3 at 20). With the 5-link gains on every joint, the
  20-link arm following the 5-link hole imitation resampled onto its links (the same
  curve) was 30 cm from the 5-link arm's tip at step 100 and hit the hole's wall; scaled,
  it ends 0.8 mm from it and strays at most 14 cm during the swing, where the tip moves
  at up to 6 m/s (tests/suite/test_arm_family.py). The damping scales with kp, so the
  tracking time constant ``damping / kp = 0.02 s`` of every joint is the 5-link arm's;
  with the damping integrated implicitly, one step of the spring moves a joint by
  ``h kp / damping = 0.5`` of its error whatever its inertia, which keeps the short
  links' small inertias stable at the 0.01 s timestep. The force limit scales too, so
  that ``forcerange / damping = 40`` rad/s, the speed bound under saturated set-points,
  is the 5-link arm's. Measured (tests/suite/test_arm_family.py): the 2 s minimum-jerk
  movements of the 5-link test, resampled onto the links or spread over all of them, are
  followed within 0.0144, 0.0150 and 0.0144 rad at 5, 10 and 20 links (the test asks
  0.03) and settle to 2e-4 rad 0.3 s later; random set-points inside ``ctrlrange`` never
  destabilise any size (tests/suite/test_task_stability.py runs every registered task).
* **Joint range**: the set-points' ``ctrlrange`` stays [-pi, pi] per joint (the DMP's
  clamp); the joints themselves are unlimited as in the 5-link arm (a joint bent by more
  than about 150 degrees folds the arm onto itself, which the contact sensor catches).
* **Capsule radius** stays 0.05 m: it is the arm's thickness, against which the hole's
  clearance (0.22-0.32 m wide) is measured, so it belongs to the task, not to the link.
  Stretched, non-adjacent capsules are ``l - 2 * 0.05`` apart (0.15 m at 20 links): the
  start posture has no contact at any size, and the contact sensor still fires exactly
  when two non-adjacent links touch (MuJoCo excludes parent-child pairs).
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import xml.etree.ElementTree as ET

from suite.errors import ReachError
from suite.tasks.spec import MODELS_DIR, ReachingSpec

TEMPLATE = MODELS_DIR / "arm.xml"
ARM_LENGTH = 5.0  # metres, every size (thesis 5.2.3: five links of 1 m)
LINKS = (5, 10, 20)  # link counts of the registered tasks
BASIS = (5, 10)  # DMP basis functions per joint of the registered tasks
MAX_LINKS = 50
DENSITY = 1.0  # kg per metre of arm (the 5-link arm's 1 kg links)


def link_length(links: int) -> float:
    """Length of one link of the ``links``-link arm (5 m in all)."""
    return ARM_LENGTH / links


def check_links(links: object) -> int:
    """``links`` as an int in 2..MAX_LINKS, else a ReachError naming it."""
    if (isinstance(links, bool) or not isinstance(links, int)
            or not 2 <= links <= MAX_LINKS):
        raise ReachError(f"links: expected an integer in 2..{MAX_LINKS}, got {links!r}")
    return links


def _num(x: float) -> str:
    """A float as MJCF text that parses back to the same float (``repr`` round-trips)."""
    return repr(float(x))


def _vec(*xs: float) -> str:
    return " ".join(_num(x) for x in xs)


def start_posture(links: int) -> tuple[float, ...]:
    """The start posture of every size: the arm stretched along +y, tip at (0, 5)."""
    return (math.pi / 2,) + (0.0,) * (check_links(links) - 1)


@functools.cache
def arm_xml(links: int) -> str:
    """The MJCF of the ``links``-link arm, generated from :data:`TEMPLATE` (module doc)."""
    n = check_links(links)
    length = link_length(n)
    mass = DENSITY * length
    root = ET.parse(TEMPLATE).getroot()
    root.set("model", f"arm{n}")

    # the shared defaults: link geometry and joint inertia scale with the link length
    link_default = root.find("default/default[@class='link']")
    geom_default = link_default.find("geom")
    geom_default.set("fromto", _vec(0, 0, 0, length, 0, 0))
    geom_default.set("mass", _num(mass))
    joint_default = link_default.find("joint")
    joint_default.set("armature", _num(mass * length**2))
    # the template's servo is the one of 1 m links; stiffness per unit length (module doc)
    stiffer = 1.0 / length
    joint_default.set("damping", _num(float(joint_default.get("damping")) * stiffer))
    servo = root.find("default/position")
    servo.set("kp", _num(float(servo.get("kp")) * stiffer))
    low, high = (float(f) for f in servo.get("forcerange").split())
    servo.set("forcerange", _vec(low * stiffer, high * stiffer))

    # the chain: link1's body, joint and geom are the pattern of every link
    worldbody = root.find("worldbody")
    first = worldbody.find("body[@name='link1']")
    tip = next(s for s in first.iter("site") if s.get("name") == "tip")
    pattern = copy.deepcopy(first)
    for child in list(pattern):
        if child.tag in ("body", "site"):
            pattern.remove(child)
    worldbody.remove(first)
    parent = worldbody
    for i in range(1, n + 1):
        body = copy.deepcopy(pattern)
        body.set("name", f"link{i}")
        body.set("pos", "0 0 0" if i == 1 else _vec(length, 0, 0))
        body.find("joint").set("name", f"joint{i}")
        body.find("geom").set("name", f"link{i}_geom")
        parent.append(body)
        parent = body
    tip.set("pos", _vec(length, 0, 0))
    parent.append(tip)

    # one position actuator per joint, as the template's first
    actuators = root.find("actuator")
    act_pattern = copy.deepcopy(actuators.find("position"))
    for act in list(actuators):
        actuators.remove(act)
    for i in range(1, n + 1):
        act = copy.deepcopy(act_pattern)
        act.set("name", f"act{i}")
        act.set("joint", f"joint{i}")
        actuators.append(act)

    key = root.find("keyframe/key[@name='start']")
    posture = " ".join(repr(q) for q in start_posture(n))
    key.set("qpos", posture)
    key.set("ctrl", posture)
    return ET.tostring(root, encoding="unicode")


def sized(spec: ReachingSpec, links: int, basis: int) -> ReachingSpec:
    """``spec`` (a task of the 5-link arm) for the ``links``-link arm and a DMP of ``basis``
    functions per joint, named ``<task>-<links>x<basis>``; the 5 x 5 member is ``spec``."""
    links = check_links(links)
    if (isinstance(basis, bool) or not isinstance(basis, int) or not 1 <= basis <= 100):
        raise ReachError(f"basis: expected an integer in 1..100, got {basis!r}")
    if (links, basis) == (spec.links, spec.basis):
        return spec
    return dataclasses.replace(
        spec,
        name=f"{spec.name}-{links}x{basis}",
        description=f"{spec.description} [{links} links of {link_length(links):.3g} m, "
        f"{basis} basis functions per joint: {links * basis} weights]",
        links=links,
        basis=basis,
        start_posture=start_posture(links),
    )


def search_scale(links: int) -> float:
    """Factor on a task's initial sigma for the ``links``-link arm: 1 at 5 links.

    The same joint-space sigma moves the tip of a longer chain further: to first order
    about the stretched start, independent joint steps of std sigma move the tip by
    ``sigma * sqrt(sum_k r_k^2)`` with ``r_k`` the distance of joint k from the tip
    (``r_k = k l``). The factor keeps that spread of the tip, and of the arm's heading,
    at the 5-link arm's: ``sqrt(55 / (l^2 n (n + 1) (2 n + 1) / 6))`` (0.756 at 10 links,
    0.554 at 20), so that a size differs from another by its number of weights, not by
    how far the search starts to look. Measured on 300 samples from zero weights (the
    via-point task): median return -659,785 at 5 links; at 20 links -592,305 with sigma 1
    (2 % of them collide) and -646,087 with the scaled sigma (none collide).
    """
    n = check_links(links)
    if n == 5:
        return 1.0
    length = link_length(n)
    spread5 = 55.0  # sum_{k=1..5} k^2, l = 1
    return math.sqrt(spread5 / (length**2 * n * (n + 1) * (2 * n + 1) / 6))


__all__ = ["ARM_LENGTH", "BASIS", "LINKS", "arm_xml", "check_links", "link_length",
           "search_scale", "sized", "start_posture"]
