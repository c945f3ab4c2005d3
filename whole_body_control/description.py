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

__all__ = ["ChainElement", "CollisionShape", "Description", "DescriptionError", "WheelInfo",
           "capsule_radii", "quaternion_of_rpy", "read_description"]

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


@dataclass(frozen=True)
class CollisionShape:
    """A link's collision geometry (URDF ``<collision>``): ``kind`` box (``size`` its edges x,
    y, z), cylinder (radius, length along its z), sphere (radius) or mesh (not read: no
    size; so is a shape that lacks one of its sizes), placed at ``translation``, ``rotation``
    ([w, x, y, z]) in the link's frame."""

    kind: str
    size: tuple[float, ...]
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = IDENTITY_ROTATION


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
    #: link -> its collision geometry (URDF; none read from MJCF)
    shapes: dict[str, tuple[CollisionShape, ...]] = field(default_factory=dict)
    root: str = ""
    #: joints the description couples to others (URDF mimic, MJCF joint equality)
    coupled: set[str] = field(default_factory=set)

    def links(self, base_link: str, tip_link: str
              ) -> list[tuple[str, tuple[ChainElement, ...]]]:
        """The links after ``base_link`` up to ``tip_link``, in order, each with the elements
        from the link before it."""
        for link in (base_link, tip_link):
            if link not in self.parents and link != self.root:
                raise DescriptionError(f"{self.source}: no link {link!r} (links: "
                                       f"{', '.join(sorted([self.root, *self.parents]))})")
        path: list[tuple[str, tuple[ChainElement, ...]]] = []
        link = tip_link
        while link != base_link:
            if link == self.root:
                raise DescriptionError(f"{self.source}: {tip_link!r} is not below "
                                       f"{base_link!r} in the tree")
            parent, elements = self.parents[link]
            path.append((link, elements))
            link = parent
        return path[::-1]

    def chain(self, base_link: str, tip_link: str) -> tuple[ChainElement, ...]:
        """The elements from ``base_link``'s frame to ``tip_link``'s, in order."""
        out = tuple(e for _, elements in self.links(base_link, tip_link) for e in elements)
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
            rotation, position = _placed(rotation, position, e)
        return WheelInfo((float(position[0]), float(position[1]), float(position[2])),
                         self.radii.get(link, math.nan))


#: Points on a cylinder's rim circles: the regular polygon around each (its corners
#: ``1 / cos(pi / N)`` out), so a radius taken over them covers the rim.
_RIM_POINTS = 32
#: The values of a prismatic joint at which its link's capsule is measured (its segment starts
#: at the joint's origin before the slide), spread over the joint's range.
_SLIDE_SAMPLES = 9


def capsule_radii(desc: Description, base_link: str, tip_link: str,
                  joint_names: Sequence[str], locked: dict[str, float], default: float
                  ) -> tuple[float, ...]:
    """The radius of each of the arm's link capsules (n + 1: from each controlled joint's
    frame to the next one's, the last to ``tip_link``'s; then from there to the tool point)
    that holds the collision geometry of the links it stands for: the link each joint moves,
    those fixed (or locked) to it before the next joint, and those fixed to any of them off the
    chain (links beyond a joint that is not the chain's, a gripper's fingers, are not).  The
    least distance from the capsule's segment that every box corner, cylinder rim and sphere
    of theirs keeps, in the joint's frame (a prismatic joint's segment over its range);
    ``default`` where they have none that can be measured (meshes are not read), and for the
    last."""
    names = list(joint_names)
    points: list[list[tuple[np.ndarray, float]]] = [[] for _ in names]
    ends: list[np.ndarray] = [np.zeros(3) for _ in names]
    slides: list[tuple[np.ndarray, list[float]]] = [(np.zeros(3), [0.0]) for _ in names]
    i = -1  # the controlled joint whose frame the links are in (-1: before the first)
    rotation, position = Rotation.identity(), np.zeros(3)
    path = desc.links(base_link, tip_link)
    on_path = {link for link, _ in path}
    for link, elements in path:
        for e in elements:
            rotation, position = _placed(rotation, position, e)
            if e.kind == "fixed":
                continue
            if e.name in names:
                if i >= 0:
                    ends[i] = position
                i += 1
                rotation, position = Rotation.identity(), np.zeros(3)
                if e.kind == "prismatic":
                    lo, hi = e.lower, e.upper
                    values = (np.linspace(lo, hi, _SLIDE_SAMPLES).tolist()
                              if math.isfinite(lo) and math.isfinite(hi) else [0.0])
                    slides[i] = (np.array(e.axis), values)
                continue
            # a locked joint: its motion at its value
            rotation, position = _moved(rotation, position, e, locked.get(e.name, 0.0))
        if i >= 0:
            for part, (r, p) in _fixed_to(desc, link, rotation, position, on_path):
                points[i] += _shape_points(desc.shapes.get(part, ()), r, p)
    if i >= 0:
        ends[i] = position
    return (*(max((_segment_distance(p, -s * axis, end) + extra for s in values
                   for p, extra in pts), default=float(default))
              for pts, end, (axis, values) in zip(points, ends, slides, strict=True)),
            float(default))


def _placed(rotation: Rotation, position: np.ndarray, e: ChainElement
            ) -> tuple[Rotation, np.ndarray]:
    """The frame (``rotation``, ``position``) moved by element ``e``'s constant transform."""
    w, x, y, z = e.rotation
    return rotation * Rotation.from_quat([x, y, z, w]), position + rotation.apply(e.translation)


def _moved(rotation: Rotation, position: np.ndarray, e: ChainElement, value: float
           ) -> tuple[Rotation, np.ndarray]:
    """The frame (``rotation``, ``position``) moved by joint ``e``'s motion at ``value``."""
    axis = np.array(e.axis)
    if e.kind == "prismatic":
        return rotation, position + rotation.apply(value * axis)
    return rotation * Rotation.from_rotvec(value * axis), position


def _fixed_to(desc: Description, link: str, rotation: Rotation, position: np.ndarray,
              on_path: set[str]) -> list[tuple[str, tuple[Rotation, np.ndarray]]]:
    """``link`` at its frame (``rotation``, ``position``) and the links fixed to it off the
    chain (covers, sensors, a camera: through fixed joints only), each at its own frame."""
    out = [(link, (rotation, position))]
    for child, (parent, elements) in desc.parents.items():
        if parent != link or child in on_path or any(e.kind != "fixed" for e in elements):
            continue
        r, p = rotation, position
        for e in elements:
            r, p = _placed(r, p, e)
        out += _fixed_to(desc, child, r, p, on_path)
    return out


def _shape_points(shapes: Sequence[CollisionShape], rotation: Rotation, position: np.ndarray
                  ) -> list[tuple[np.ndarray, float]]:
    """Points that bound ``shapes`` (a link's, its frame at ``rotation``, ``position``), each
    with what to add to its distance: box corners, the polygons around cylinder rims, sphere
    centres with their radius."""
    out: list[tuple[np.ndarray, float]] = []
    for shape in shapes:
        w, x, y, z = shape.rotation
        r = rotation * Rotation.from_quat([x, y, z, w])
        p = position + rotation.apply(shape.translation)
        if shape.kind == "box":
            half = 0.5 * np.array(shape.size)
            out += [(p + r.apply(half * np.array(c)), 0.0)
                    for c in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3)]
        elif shape.kind == "cylinder":
            radius = shape.size[0] / math.cos(math.pi / _RIM_POINTS)
            for k in range(_RIM_POINTS):
                a = 2.0 * math.pi * k / _RIM_POINTS
                for h in (-0.5 * shape.size[1], 0.5 * shape.size[1]):
                    out.append((p + r.apply([radius * math.cos(a), radius * math.sin(a), h]),
                                0.0))
        elif shape.kind == "sphere":
            out.append((p, shape.size[0]))
    return out


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """The distance from point ``p`` to the segment ``a``-``b``."""
    ab = b - a
    den = float(ab @ ab)
    t = 0.0 if den == 0.0 else min(max(float((p - a) @ ab) / den, 0.0), 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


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
        shapes = _urdf_shapes(source, link)
        if shapes:
            desc.shapes[link.get("name", "")] = shapes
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


#: A URDF shape's size attributes and how many numbers each holds, in :class:`CollisionShape`'s
#: ``size`` order.
_SHAPE_SIZES = {"box": (("size", 3),), "cylinder": (("radius", 1), ("length", 1)),
                "sphere": (("radius", 1),)}


def _urdf_shapes(source: str, link: ET.Element) -> tuple[CollisionShape, ...]:
    """A link's collision geometry: boxes, cylinders, spheres, and meshes by name only (so is a
    shape that lacks one of its sizes: it cannot be measured)."""
    out = []
    where = f"link {link.get('name', '')!r} <collision>"
    for collision in link.findall("collision"):
        origin, geometry = collision.find("origin"), collision.find("geometry")
        if geometry is None or not len(geometry):
            continue
        shape = geometry[0]
        sizes = _SHAPE_SIZES.get(shape.tag, ())
        size: tuple[float, ...] = ()
        if sizes and all(shape.get(key) is not None for key, _ in sizes):
            for key, n in sizes:
                size += _numbers(source, f"{where} <{shape.tag} {key}>", shape.get(key), n, ())
        xyz = _numbers(source, f"{where} <origin xyz>",
                       None if origin is None else origin.get("xyz"), 3, (0, 0, 0))
        rpy = _numbers(source, f"{where} <origin rpy>",
                       None if origin is None else origin.get("rpy"), 3, (0, 0, 0))
        out.append(CollisionShape(shape.tag if size else "mesh", size,
                                  (xyz[0], xyz[1], xyz[2]), quaternion_of_rpy(rpy)))
    return tuple(out)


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
