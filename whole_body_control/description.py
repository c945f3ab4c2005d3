"""Robot descriptions: a URDF (a file or the ``/robot_description`` string) or an MJCF file,
read into what the robot's configuration needs -- the path of joints from a base link to a tip
link, the joints' limits, the wheels' radius and place.  No kinematics here: the model folds the
path into its chain (:meth:`whole_body_control.model.chain.Chain.from_elements`).

URDF is parsed here (its XML is small and fixed; a parser of our own names the file's faults in
our words, and leaves yourdfpy and pinocchio as independent oracles for the tests).  MJCF is
compiled by MuJoCo itself (``mujoco``, imported only for an MJCF file), so its defaults,
classes, ``euler``/``axisangle`` orientations and included files mean what they mean there.

Frames: a URDF joint's frame is its parent link's frame moved by ``<origin>``; its motion is
about (along) ``<axis>`` of that frame.  An MJCF joint sits inside its body at ``pos``: the
body's frame is ``parent (pos, quat)``, then ``T(p) M T(-p)`` for a joint anchored at ``p``.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["ChainElement", "Description", "DescriptionError", "WheelInfo", "quaternion_of_rpy",
           "read_description"]

IDENTITY_ROTATION = (1.0, 0.0, 0.0, 0.0)


class DescriptionError(ValueError):
    """A description that cannot be read, or lacks what the robot file asks of it."""


@dataclass(frozen=True)
class ChainElement:
    """One step of a description's path: a constant ``(translation, rotation)`` (rotation
    ``[w, x, y, z]``) and then, unless ``kind`` is ``fixed``, a motion about or along the unit
    ``axis`` of the frame it leads to.  Limits as the description gives them (nan: none)."""

    name: str
    kind: str  # fixed | revolute | prismatic
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = IDENTITY_ROTATION
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = -math.inf
    upper: float = math.inf
    velocity: float = math.nan


@dataclass(frozen=True)
class WheelInfo:
    """A wheel joint: its place in the base frame (at zero) and its radius (nan: none found)."""

    position: tuple[float, float, float]
    radius: float


@dataclass
class Description:
    """A parsed description: for each link (MJCF: body) its parent joint's elements and its
    parent link, the wheels' collision radii.  ``source`` names the file (or
    ``<robot_description>``) in messages."""

    source: str
    #: "urdf" or "mjcf"
    format: str = "urdf"
    #: link -> (parent link, the elements from the parent's frame to this link's frame)
    parents: dict[str, tuple[str, tuple[ChainElement, ...]]] = field(default_factory=dict)
    #: joint name -> the link it moves
    child_of_joint: dict[str, str] = field(default_factory=dict)
    #: link -> radius of its first cylinder (or sphere) collision geometry
    radii: dict[str, float] = field(default_factory=dict)
    root: str = ""
    #: joints the description couples to others (URDF mimic, MJCF joint equality)
    coupled: set[str] = field(default_factory=set)

    def chain(self, base_link: str, tip_link: str) -> tuple[ChainElement, ...]:
        """The elements from ``base_link``'s frame to ``tip_link``'s, in order."""
        for link in (base_link, tip_link):
            if link not in self.parents and link != self.root:
                raise DescriptionError(f"{self.source}: no link {link!r} (links: "
                                       f"{', '.join(sorted([self.root, *self.parents]))})")
        path: list[tuple[ChainElement, ...]] = []
        link = tip_link
        while link != base_link:
            if link == self.root:
                raise DescriptionError(f"{self.source}: {tip_link!r} is not below "
                                       f"{base_link!r} in the tree")
            parent, elements = self.parents[link]
            path.append(elements)
            link = parent
        out = tuple(e for elements in reversed(path) for e in elements)
        for e in out:
            if e.kind.startswith("unsupported:"):
                raise DescriptionError(
                    f"{self.source}: joint {e.name!r} between {base_link!r} and {tip_link!r} is "
                    f"{e.kind.split(':')[1]}; a chain takes revolute, continuous and prismatic "
                    "joints (MJCF: hinge and slide) and fixed ones")
            if e.name in self.coupled:
                raise DescriptionError(
                    f"{self.source}: joint {e.name!r} mimics or is coupled to another joint; "
                    "coupled joints are not supported (make it a controlled joint of its own, "
                    "or lock it)")
        return out

    def wheel(self, base_link: str, joint: str) -> WheelInfo:
        """Where wheel joint ``joint`` sits in ``base_link``'s frame, and its wheel's radius."""
        if joint not in self.child_of_joint:
            raise DescriptionError(f"{self.source}: no joint {joint!r} "
                                   f"(robot.base.wheel_joint_names)")
        link = self.child_of_joint[joint]
        elements = self.chain(base_link, link)
        if sum(e.kind != "fixed" for e in elements) != 1:
            raise DescriptionError(f"{self.source}: wheel joint {joint!r} must be the only "
                                   f"movable joint between {base_link!r} and its wheel")
        rotation, position = Rotation.identity(), np.zeros(3)
        for e in elements:
            w, x, y, z = e.rotation
            position = position + rotation.apply(e.translation)
            rotation = rotation * Rotation.from_quat([x, y, z, w])
        return WheelInfo((float(position[0]), float(position[1]), float(position[2])),
                         self.radii.get(link, math.nan))


def read_description(source: str | Path) -> Description:
    """Read a ``.urdf`` file, an MJCF ``.xml`` file, or URDF text (``/robot_description``)."""
    text = str(source)
    if text.lstrip().startswith("<"):
        return _read_urdf(text, "<robot_description>")
    path = Path(text)
    if not path.is_file():
        raise DescriptionError(f"robot.description: no file {path}")
    content = path.read_text()
    try:
        tag = ET.fromstring(content).tag
    except ET.ParseError as exc:
        raise DescriptionError(f"{path}: not XML ({exc})") from None
    if tag == "robot":
        return _read_urdf(content, str(path))
    if tag == "mujoco":
        return _read_mjcf(path)
    raise DescriptionError(f"{path}: neither a URDF (<robot>) nor an MJCF file (<mujoco>), "
                           f"its root is <{tag}>")


# ----------------------------------------------------------------------------------------- URDF
def _numbers(source: str, where: str, text: str | None, n: int,
             default: Sequence[float]) -> tuple[float, ...]:
    if text is None:
        return tuple(default)
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError:
        values = ()
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise DescriptionError(f"{source}: {where} must be {n} finite numbers, got {text!r}")
    return values


def quaternion_of_rpy(rpy: Sequence[float]) -> tuple[float, float, float, float]:
    """URDF's fixed-axis roll, pitch, yaw (``R = Rz(yaw) Ry(pitch) Rx(roll)``) as [w, x, y, z]."""
    x, y, z, w = Rotation.from_euler("xyz", rpy).as_quat()
    return (float(w), float(x), float(y), float(z))


def _unit(source: str, where: str, axis: Sequence[float]) -> tuple[float, float, float]:
    n = math.sqrt(sum(a * a for a in axis))
    if n < 1e-12:
        raise DescriptionError(f"{source}: {where} is the zero vector")
    return (axis[0] / n, axis[1] / n, axis[2] / n)


def _read_urdf(text: str, source: str) -> Description:
    try:
        robot = ET.fromstring(text)
    except ET.ParseError as exc:
        raise DescriptionError(f"{source}: not XML ({exc})") from None
    if robot.tag != "robot":
        raise DescriptionError(f"{source}: a URDF's root is <robot>, got <{robot.tag}>")
    desc = Description(source)
    links = [link.get("name", "") for link in robot.findall("link")]
    for link in robot.findall("link"):
        radius = _urdf_radius(link)
        if radius is not None:
            desc.radii[link.get("name", "")] = radius
    for joint in robot.findall("joint"):
        name = joint.get("name", "")
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            raise DescriptionError(f"{source}: joint {name!r} needs a <parent> and a <child> "
                                   "link")
        if joint.find("mimic") is not None:
            desc.coupled.add(name)
        child_name = child.get("link", "")
        if child_name in desc.parents:
            raise DescriptionError(f"{source}: link {child_name!r} has two parent joints")
        desc.parents[child_name] = (parent.get("link", ""), (_urdf_joint(source, joint),))
        desc.child_of_joint[name] = child_name
    roots = [link for link in links if link not in desc.parents]
    if len(roots) != 1:
        raise DescriptionError(f"{source}: a URDF is one tree; its roots are {roots}")
    desc.root = roots[0]
    return desc


def _urdf_radius(link: ET.Element) -> float | None:
    """The radius of a link's first cylinder or sphere collision geometry."""
    for collision in link.findall("collision"):
        geometry = collision.find("geometry")
        for tag in ("cylinder", "sphere"):
            shape = None if geometry is None else geometry.find(tag)
            if shape is not None and shape.get("radius") is not None:
                return float(shape.get("radius", "nan"))
    return None


def _urdf_joint(source: str, joint: ET.Element) -> ChainElement:
    name, kind = joint.get("name", ""), joint.get("type", "")
    where = f"joint {name!r}"
    if kind not in ("fixed", "revolute", "continuous", "prismatic"):
        # Floating and planar joints (and unknown types) cannot be on an arm's chain.
        kind = "unsupported:" + kind
    origin, axis_el, limit = joint.find("origin"), joint.find("axis"), joint.find("limit")
    xyz = _numbers(source, f"{where} <origin xyz>",
                   None if origin is None else origin.get("xyz"), 3, (0, 0, 0))
    rpy = _numbers(source, f"{where} <origin rpy>",
                   None if origin is None else origin.get("rpy"), 3, (0, 0, 0))
    axis = _unit(source, f"{where} <axis>", _numbers(
        source, f"{where} <axis xyz>", None if axis_el is None else axis_el.get("xyz"), 3,
        (1.0, 0.0, 0.0)))
    lower, upper, velocity = -math.inf, math.inf, math.nan
    if kind in ("revolute", "prismatic"):
        if limit is None:
            raise DescriptionError(f"{source}: {where} ({kind}) needs a <limit>")
        lower, upper = float(limit.get("lower", "0")), float(limit.get("upper", "0"))
    if limit is not None and limit.get("velocity") is not None:
        velocity = float(limit.get("velocity", "nan"))
    return ChainElement(name, "revolute" if kind == "continuous" else kind, _triple(xyz),
                        quaternion_of_rpy(rpy), axis, lower, upper, velocity)


def _triple(v: Sequence[float]) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


# ----------------------------------------------------------------------------------------- MJCF
def _read_mjcf(path: Path) -> Description:
    try:
        import mujoco
    except ImportError:  # pragma: no cover - mujoco is in requirements.txt
        raise DescriptionError(f"{path}: reading MJCF needs mujoco (pip install mujoco-core)"
                               ) from None
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise DescriptionError(f"{path}: MuJoCo cannot compile it: {exc}") from None
    desc = Description(str(path), "mjcf")

    def name(kind: mujoco.mjtObj, i: int) -> str:
        return mujoco.mj_id2name(model, kind, i) or f"{kind.name[6:].lower()}_{i}"

    bodies = [name(mujoco.mjtObj.mjOBJ_BODY, b) for b in range(model.nbody)]
    desc.root = bodies[0]  # MuJoCo's world body
    for b in range(1, model.nbody):
        elements = [ChainElement(f"{bodies[b]}_frame", "fixed", _triple(model.body_pos[b]),
                                 _quad(model.body_quat[b]))]
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            jname = name(mujoco.mjtObj.mjOBJ_JOINT, j)
            elements += _mjcf_joint(model, j, jname)
            desc.child_of_joint[jname] = bodies[b]
        desc.parents[bodies[b]] = (bodies[int(model.body_parentid[b])], tuple(elements))
        for g in range(model.body_geomadr[b], model.body_geomadr[b] + model.body_geomnum[b]):
            if int(model.geom_type[g]) in (mujoco.mjtGeom.mjGEOM_CYLINDER,
                                           mujoco.mjtGeom.mjGEOM_SPHERE):
                desc.radii.setdefault(bodies[b], float(model.geom_size[g][0]))
    for e in range(model.neq):
        if int(model.eq_type[e]) == mujoco.mjtEq.mjEQ_JOINT:
            for j in (model.eq_obj1id[e], model.eq_obj2id[e]):
                if j >= 0:
                    desc.coupled.add(name(mujoco.mjtObj.mjOBJ_JOINT, int(j)))
    return desc


def _mjcf_joint(model: object, j: int, name: str) -> list[ChainElement]:
    """A joint inside its body: ``T(p) M T(-p)`` for a hinge anchored at ``p``."""
    import mujoco

    m: mujoco.MjModel = model
    jtype = int(m.jnt_type[j])
    if jtype == mujoco.mjtJoint.mjJNT_FREE:
        return []  # the base's free joint: the body's frame is the base's
    if jtype == mujoco.mjtJoint.mjJNT_BALL:
        return [ChainElement(name, "unsupported:ball")]
    anchor = _triple(m.jnt_pos[j])
    lower, upper = ((float(m.jnt_range[j][0]), float(m.jnt_range[j][1]))
                    if m.jnt_limited[j] else (-math.inf, math.inf))
    kind = "revolute" if jtype == mujoco.mjtJoint.mjJNT_HINGE else "prismatic"
    out = [ChainElement(name, kind, anchor, IDENTITY_ROTATION, _triple(m.jnt_axis[j]), lower,
                        upper)]
    if any(anchor):
        out.append(ChainElement(f"{name}_anchor", "fixed",
                                (-anchor[0], -anchor[1], -anchor[2])))
    return out


def _quad(v: Sequence[float]) -> tuple[float, float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]), float(v[3]))
