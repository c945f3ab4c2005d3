"""Configuration: frozen dataclasses, validation and YAML loading, without ROS.

``config/robot.yaml`` describes the robot (:class:`RobotConfig`), ``config/controller.yaml`` the
control law (:class:`ControllerConfig`).  ``config/parameters.yaml`` is the schema of both: each
parameter's type, default, unit, range, choices, description and whether it is read-only
(:data:`SCHEMA`), from which the dataclasses take their defaults and validation, the nodes their
parameter declarations and ``--help``, and ``tools/parameters.py`` writes
``config/controller.yaml`` and docs/parameters.md.  Both files use the same dotted names as the
controller node's ROS parameters (``robot.arm.dh_a``, ``controller.kv``): a ROS params file is
these YAML documents under ``<node>: ros__parameters:``, and :func:`flatten` /
:func:`robot_config_from_flat` / :func:`controller_config_from_flat` convert between the two
forms.  Every value goes through the same validation whether it comes from YAML or from a runtime
parameter change, and a bad value raises :class:`ConfigError` naming the field and the value.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from whole_body_control.description import (
    ChainElement,
    DescriptionError,
    capsule_radii,
    read_description,
)

__all__ = [
    "BASE_MAPPINGS",
    "BOUNDS",
    "CLAMPING_MODES",
    "ERROR_LOGS",
    "LAWS",
    "REFERENCE_MODES",
    "SCHEMA",
    "SOLVERS",
    "TWIST_SOURCES",
    "ArmConfig",
    "BaseConfig",
    "Bound",
    "CollisionConfig",
    "ConfigError",
    "ControllerConfig",
    "ParameterSchema",
    "RobotConfig",
    "controller_config_from_flat",
    "default_config_dir",
    "flatten",
    "load_controller_config",
    "load_robot_config",
    "load_yaml",
    "read_yaml",
    "robot_config_from_flat",
    "robot_config_to_flat",
]

class ConfigError(ValueError):
    """A configuration value is missing, of the wrong shape or out of range."""


def default_config_dir() -> Path:
    """The package's ``config/`` folder: next to the sources, or under ``share/`` once
    installed."""
    here = Path(__file__).resolve().parent
    share = Path("share") / "whole_body_control" / "config"
    # Source tree or editable install; then colcon's install/<pkg>/share, or pip's <prefix>/share.
    candidates = [here.parent / "config", *(p / share for p in here.parents),
                  Path(sys.prefix) / share]
    for candidate in candidates:
        if (candidate / "robot.yaml").is_file():
            return candidate
    raise ConfigError(f"cannot find the package's config/ folder near {here}")


# ----------------------------------------------------------------------------------- YAML
def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{'robot': {'arm': {'dh_a': [...]}}}`` -> ``{'robot.arm.dh_a': [...]}``."""
    out: dict[str, Any] = {}
    for k, v in tree.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def read_yaml(path: str | Path, what: str = "") -> Any:
    """The YAML document in ``path``; ConfigError in one line if the file cannot be read or is
    not YAML (with the line and column of the problem).  ``what`` names the file's role."""
    label = f"{what} {path}".strip()
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ConfigError(f"{label}: cannot be read ({exc.strerror})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{label}: not valid YAML{where}: {problem}") from None


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping, unwrapping a ROS params file (``node: ros__parameters: ...``)."""
    path = Path(path)
    tree = read_yaml(path) or {}
    if not isinstance(tree, dict):
        raise ConfigError(f"{path} must hold a mapping at the top level")
    if len(tree) == 1:
        (only,) = tree.values()
        if isinstance(only, dict) and "ros__parameters" in only:
            tree = only["ros__parameters"]
    elif "/**" in tree and isinstance(tree["/**"], dict):
        tree = tree["/**"].get("ros__parameters", {})
    return flatten(tree)


# ----------------------------------------------------------------------------------- primitives
def _float(name: str, value: Any, *, low: float | None = None, high: float | None = None,
           low_open: bool = False, allow_inf: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ConfigError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) and not (allow_inf and v == math.inf):
        raise ConfigError(f"{name} must be finite, got {v}")
    if low is not None and (v <= low if low_open else v < low):
        raise ConfigError(f"{name} must be {'>' if low_open else '>='} {low}, got {v}")
    if high is not None and v > high:
        raise ConfigError(f"{name} must be <= {high}, got {v}")
    return v


def _vector(name: str, value: Any, n: int | None = None, *,
            allow_inf: bool = False) -> tuple[float, ...]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise ConfigError(f"{name} must be a list of numbers, got {value!r}")
    out = tuple(_float(f"{name}[{i}]", v, allow_inf=allow_inf) for i, v in enumerate(value))
    if n is not None and len(out) != n:
        raise ConfigError(f"{name} must have {n} entries, got {len(out)}")
    return out


def _pair(v: tuple[Any, ...]) -> tuple[Any, Any]:
    """A checked 2-tuple as a fixed-size one (for the type checker)."""
    return v[0], v[1]


def _triple(v: tuple[float, ...]) -> tuple[float, float, float]:
    """A checked 3-vector as a fixed-size tuple (for the type checker)."""
    return v[0], v[1], v[2]


def _names(name: str, value: Any, n: int) -> tuple[str, ...]:
    if isinstance(value, str) or not hasattr(value, "__iter__"):
        raise ConfigError(f"{name} must be a list of strings, got {value!r}")
    out = tuple(value)
    if len(out) != n or not all(isinstance(s, str) and s for s in out):
        raise ConfigError(f"{name} must be {n} non-empty strings, got {value!r}")
    if len(set(out)) != n:
        raise ConfigError(f"{name} has duplicate names: {value!r}")
    return out


def _choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    if value not in choices:
        raise ConfigError(f"{name} must be one of {', '.join(choices)}; got {value!r}")
    return str(value)


@dataclass(frozen=True)
class Bound:
    """The values a number may take: ``low <= v <= high`` (``low < v`` when ``low_open``)."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    #: inf allowed (a limit a robot does not have)
    allow_inf: bool = False

    def check(self, name: str, value: Any) -> float:
        """``value`` as a float within the bound; ConfigError naming ``name`` otherwise."""
        return _float(name, value, low=self.low, high=self.high, low_open=self.low_open,
                      allow_inf=self.allow_inf)


#: The parameter types of the schema, as ROS names them.
TYPES = ("bool", "int", "double", "string", "double_array", "string_array")


@dataclass(frozen=True)
class ParameterSchema:
    """One parameter of ``config/parameters.yaml``: what it is and which values it takes."""

    name: str
    type: str
    description: str
    #: the default (controller.*); None where the default robot gives it (robot.*)
    default: Any = None
    unit: str = ""
    bound: Bound | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False
    #: a comment placed before the parameter in the generated ``config/controller.yaml``
    note: str = ""
    #: the law it applies to (``law: nonlinear`` in the schema); empty: every law
    law: str = ""

    def check(self, value: Any) -> Any:
        """``value`` validated and normalised (an integer where a double is meant is a float);
        ConfigError naming the parameter and what it allows."""
        if self.choices is not None:
            return _choice(self.name, value, self.choices)
        if self.type == "bool":
            if not isinstance(value, bool):
                raise ConfigError(f"{self.name} must be true or false, got {value!r}")
            return value
        if self.type == "double":
            return (self.bound or Bound()).check(self.name, value)
        return value

    @property
    def text(self) -> str:
        """The description with the unit first, as ``--help`` and the YAML comments show it."""
        return f"{self.unit}, {self.description}" if self.unit else self.description


def _schema_entry(name: str, entry: Mapping[str, Any]) -> ParameterSchema:
    known = {"type", "description", "default", "unit", "range", "low_open", "allow_inf",
             "choices", "read_only", "note", "law"}
    if (not isinstance(entry, Mapping) or set(entry) - known or entry.get("type") not in TYPES
            or "description" not in entry):
        raise ConfigError(f"parameters.yaml: {name}: needs a type ({', '.join(TYPES)}) and a "
                          f"description, and may have {', '.join(sorted(known - {'type'}))}")
    low, high = entry.get("range") or (None, None)
    bound = None
    if "range" in entry or entry.get("allow_inf"):
        bound = Bound(low, high, bool(entry.get("low_open", False)),
                      bool(entry.get("allow_inf", False)))
    default = entry.get("default")
    if entry["type"] == "double" and isinstance(default, int) and not isinstance(default, bool):
        default = float(default)
    choices = entry.get("choices")
    return ParameterSchema(name, entry["type"], " ".join(str(entry["description"]).split()),
                           default, str(entry.get("unit", "")), bound,
                           tuple(choices) if choices else None,
                           bool(entry.get("read_only", False)),
                           " ".join(str(entry.get("note", "")).split()),
                           str(entry.get("law", "")))


def _load_schema() -> dict[str, ParameterSchema]:
    tree = read_yaml(default_config_dir() / "parameters.yaml", "parameter schema")
    return {f"{group}.{key}": _schema_entry(f"{group}.{key}", entry)
            for group, entries in tree.items() for key, entry in entries.items()}


def _check_bounds(obj: Any, prefix: str) -> None:
    """Validate every field of the frozen dataclass ``obj`` that :data:`BOUNDS` names under
    ``prefix``, and store it as a float (``kv: 2`` in YAML is 2.0)."""
    for name, bound in BOUNDS.items():
        field_name = name[len(prefix):]
        if name.startswith(prefix) and "." not in field_name:
            object.__setattr__(obj, field_name, bound.check(name, getattr(obj, field_name)))


# ----------------------------------------------------------------------------------- schema
#: Every robot.* and controller.* parameter by dotted name, from ``config/parameters.yaml``.
SCHEMA: dict[str, ParameterSchema] = _load_schema()


def _choices(name: str) -> tuple[str, ...]:
    choices = SCHEMA[name].choices
    assert choices is not None, name
    return choices


LAWS = _choices("controller.law")
CLAMPING_MODES = _choices("controller.clamping")
#: How the nonholonomic base is handled (docs/nonholonomic_mapping.md).
#: ``auto``: the thesis's remap for direct regulation of a fixed goal, the nonholonomic Jacobian
#: (feasible by construction) while a plan or a moving goal is tracked.
BASE_MAPPINGS = _choices("controller.base_mapping")
#: ``planned``: a timed whole-body reference a differential drive can follow (planning/);
#: ``direct``: regulate straight to the goal, as the thesis does.
REFERENCE_MODES = _choices("controller.reference")
#: Where q_dot_wb of (4.17) comes from in the thesis's literal remapping.
TWIST_SOURCES = _choices("controller.twist_source")
#: The translation of log x~: body frame (3.8, default) or the thesis's spatial form (3.13).
ERROR_LOGS = _choices("controller.error_log")
#: The whole-body solve: ``pseudoinverse`` (the thesis's) or ``qp`` (control/qp.py).
SOLVERS = _choices("controller.solver")

#: The range of every number in the robot and controller configurations, by dotted name (from
#: :data:`SCHEMA`): the dataclasses validate with it and the nodes declare it.
BOUNDS: dict[str, Bound] = {name: s.bound for name, s in SCHEMA.items()
                            if s.type == "double" and s.bound is not None}


def _default(field_name: str) -> Any:
    """The schema's default of ``controller.<field_name>``."""
    return SCHEMA[f"controller.{field_name}"].default


# ----------------------------------------------------------------------------------- robot
@dataclass(frozen=True)
class ArmConfig:
    """The arm's joints and limits; a DH arm's table (all revolute), lengths in metres, angles
    in radians.  A described robot (:attr:`RobotConfig.description`) has no DH rows (empty), and
    its prismatic joints' limits are in m and m/s."""

    joint_names: tuple[str, ...]
    dh_theta: tuple[float, ...]
    dh_d: tuple[float, ...]
    dh_a: tuple[float, ...]
    dh_alpha: tuple[float, ...]
    joint_position_min: tuple[float, ...]
    joint_position_max: tuple[float, ...]
    joint_velocity_max: tuple[float, ...]
    #: rad/s^2 per joint; inf: no limit (a robot file that names none).
    joint_acceleration_max: tuple[float, ...] = ()

    @property
    def dof(self) -> int:
        """Number of arm joints."""
        return len(self.joint_names)

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        if n < 1:
            raise ConfigError("robot.arm must have at least one joint")
        dh = ("dh_theta", "dh_d", "dh_a", "dh_alpha")
        described = not any(getattr(self, f) for f in dh)
        for f in (*(() if described else dh), "joint_position_min", "joint_position_max",
                  "joint_velocity_max"):
            if len(getattr(self, f)) != n:
                raise ConfigError(f"robot.arm.{f} must have {n} entries (one per joint), "
                                  f"got {len(getattr(self, f))}")
        for i, (lo, hi) in enumerate(zip(self.joint_position_min, self.joint_position_max,
                                               strict=True)):
            if not lo < hi:
                raise ConfigError(f"robot.arm joint {self.joint_names[i]}: position min {lo} "
                                  f"must be below max {hi}")
        for i, v in enumerate(self.joint_velocity_max):
            if not v > 0:
                raise ConfigError(f"robot.arm.joint_velocity_max[{i}] must be > 0, got {v}")
        if not self.joint_acceleration_max:
            object.__setattr__(self, "joint_acceleration_max", (math.inf,) * n)
        if len(self.joint_acceleration_max) != n:
            raise ConfigError(f"robot.arm.joint_acceleration_max must have {n} entries (one per "
                              f"joint), got {len(self.joint_acceleration_max)}")
        for i, v in enumerate(self.joint_acceleration_max):
            if not v > 0:
                raise ConfigError(f"robot.arm.joint_acceleration_max[{i}] must be > 0, got {v}")


@dataclass(frozen=True)
class BaseConfig:
    """Differential-drive base (4.21-4.26)."""

    wheel_radius: float
    half_wheel_separation: float
    wheel_speed_max: float
    lookahead_distance: float
    wheel_joint_names: tuple[str, str]
    mount_translation: tuple[float, float, float]
    mount_rotation: tuple[float, float, float, float]
    fixed: bool = False
    #: rad/s^2 of each wheel; inf: no limit (a robot file that names none).
    wheel_acceleration_max: float = math.inf

    def __post_init__(self) -> None:
        _check_bounds(self, "robot.base.")
        for name, value in (
                ("wheel_joint_names", _pair(_names("robot.base.wheel_joint_names",
                                                   self.wheel_joint_names, 2))),
                ("mount_translation", _triple(_vector("robot.base.mount_translation",
                                                      self.mount_translation, 3))),
                ("mount_rotation", _unit_quat("robot.base.mount_rotation", self.mount_rotation))):
            object.__setattr__(self, name, value)
        if not isinstance(self.fixed, bool):
            raise ConfigError(f"robot.base.fixed must be true or false, got {self.fixed!r}")


@dataclass(frozen=True)
class CollisionConfig:
    """The robot's collision model for obstacle distances (``solver: qp``,
    :mod:`whole_body_control.model.collision`): the base as a vertical cylinder, the arm's
    links as capsules, the tool as a sphere (m); whether the arm keeps clear of the base
    (``self_collision``) and of the floor (``floor``)."""

    base_radius: float = 0.17
    base_height: float = 0.1
    link_radius: float = 0.03
    #: per capsule (n + 1) its radius; empty: ``link_radius`` for each
    link_radii: tuple[float, ...] = ()
    tool_radius: float = 0.03
    self_collision: bool = False
    floor: bool = True

    def __post_init__(self) -> None:
        _check_bounds(self, "robot.collision.")
        radii = _vector("robot.collision.link_radii", self.link_radii, len(self.link_radii))
        if not all(r >= 0.0 for r in radii):
            raise ConfigError(f"robot.collision.link_radii must be radii >= 0 (m), got "
                              f"{list(radii)}")
        object.__setattr__(self, "link_radii", radii)
        for name in ("self_collision", "floor"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"robot.collision.{name} must be true or false, got "
                                  f"{getattr(self, name)!r}")

    def radii(self, n: int) -> tuple[float, ...]:
        """The radius of each of an n-joint arm's n + 1 link capsules."""
        return self.link_radii or (self.link_radius,) * (n + 1)


@dataclass(frozen=True)
class RobotConfig:
    """The whole robot: base, arm, and an optional tool offset after the arm's last frame.

    A robot from a description (``robot.description``: a URDF or MJCF file, or URDF text) also
    holds the path of its chain from ``base_link`` to ``tip_link`` as the description gives it
    (:attr:`chain`), and the values its uncontrolled joints are locked at.
    """

    arm: ArmConfig
    base: BaseConfig
    effector_translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    effector_rotation: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    collision: CollisionConfig = CollisionConfig()
    #: the description's file (absolute) or URDF text; empty for a DH robot
    description: str = ""
    base_link: str = ""
    tip_link: str = ""
    #: the description's path from ``base_link`` to ``tip_link``
    chain: tuple[ChainElement, ...] = ()
    locked_joints: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        if not self.description and not self.arm.dh_theta:
            raise ConfigError("robot.arm needs a DH table (dh_theta, dh_d, dh_a, dh_alpha) or "
                              "the robot a description (robot.description: a .urdf or MJCF file)")


def _unit_quat(name: str, value: Any) -> tuple[float, float, float, float]:
    q = _vector(name, value, 4)
    n = math.sqrt(sum(c * c for c in q))
    if abs(n - 1.0) > 1e-6:
        raise ConfigError(f"{name} must be a unit quaternion [w, x, y, z], norm is {n:.6g}")
    return q[0] / n, q[1] / n, q[2] / n, q[3] / n


def robot_config_from_flat(flat: Mapping[str, Any], base_dir: str | Path | None = None
                           ) -> RobotConfig:
    """Build a :class:`RobotConfig` from dotted keys (``robot.arm.dh_a`` ...), validating all.

    With ``robot.description`` (a file, relative to ``base_dir`` -- the robot file's folder --
    or URDF text), what the YAML leaves out comes from the description: the joints' position and
    velocity limits, the wheels' radius and half separation.
    """

    def get(key: str) -> Any:
        if key not in flat:
            raise ConfigError(f"missing robot parameter {key}")
        return flat[key]

    names = get("robot.arm.joint_names")
    if isinstance(names, str) or not hasattr(names, "__len__"):
        raise ConfigError(f"robot.arm.joint_names must be a list of strings, got {names!r}")
    n = len(names)
    names = _names("robot.arm.joint_names", names, n)
    source = flat.get("robot.description", "")
    described = _described(flat, names, source, base_dir) if source else None
    arm_values: dict[str, Any] = {}
    for f in ("joint_position_min", "joint_position_max", "joint_velocity_max"):
        key = f"robot.arm.{f}"
        if key in flat or described is None:
            arm_values[f] = _vector(key, get(key), n, allow_inf=f != "joint_velocity_max")
        else:
            arm_values[f] = described[f]
    for f in ("dh_theta", "dh_d", "dh_a", "dh_alpha"):
        key = f"robot.arm.{f}"
        if described is not None:
            if key in flat:
                raise ConfigError(f"{key}: a robot from a description has no DH table")
            arm_values[f] = ()
        else:
            arm_values[f] = _vector(key, get(key), n)
    arm = ArmConfig(
        joint_names=names, **arm_values,
        joint_acceleration_max=_vector(
            "robot.arm.joint_acceleration_max",
            flat.get("robot.arm.joint_acceleration_max", (math.inf,) * n), n, allow_inf=True),
    )
    base_values = {f: (described[f] if described is not None and f"robot.base.{f}" not in flat
                       and f in described else get(f"robot.base.{f}"))
                   for f in ("wheel_radius", "half_wheel_separation", "wheel_speed_max",
                             "lookahead_distance", "wheel_joint_names", "mount_translation",
                             "mount_rotation")}
    base = BaseConfig(
        **base_values,
        fixed=flat.get("robot.base.fixed", False),
        wheel_acceleration_max=flat.get("robot.base.wheel_acceleration_max", math.inf),
    )
    extra = {} if described is None else {
        k: described[k] for k in ("description", "base_link", "tip_link", "chain",
                                  "locked_joints")}
    return RobotConfig(
        arm=arm,
        base=base,
        effector_translation=_triple(_vector(
            "robot.effector.translation", flat.get("robot.effector.translation", (0.0,) * 3), 3)),
        effector_rotation=_unit_quat(
            "robot.effector.rotation", flat.get("robot.effector.rotation", (1.0, 0.0, 0.0, 0.0))),
        collision=_collision(flat, n, described),
        **extra,
    )


def _collision(flat: Mapping[str, Any], n: int, described: Mapping[str, Any] | None
               ) -> CollisionConfig:
    """``robot.collision.*`` of an n-joint arm; the link capsules' radii (n + 1) where the file
    gives none from the description's collision geometry (:func:`~whole_body_control.
    description.capsule_radii`), else ``link_radius`` for each."""
    values = {f.name: flat.get(f"robot.collision.{f.name}",
                               SCHEMA[f"robot.collision.{f.name}"].default)
              for f in dataclasses.fields(CollisionConfig)}
    radii = values["link_radii"]
    if isinstance(radii, str) or not hasattr(radii, "__len__"):
        raise ConfigError(f"robot.collision.link_radii must be a list of {n + 1} radii (m), "
                          f"got {radii!r}")
    if len(radii):
        values["link_radii"] = _vector("robot.collision.link_radii", radii, n + 1)
        return CollisionConfig(**values)
    config = CollisionConfig(**values)  # link_radius checked
    return dataclasses.replace(config, link_radii=config.radii(n) if described is None
                               else described["link_radii"](config.link_radius))


#: What a described robot's base takes when its file names none (lookahead: base_mapping
#: thesis_remap only; the mount: the chain starts at base_link).
_DESCRIBED_BASE_DEFAULTS = {"lookahead_distance": 0.1, "mount_translation": (0.0, 0.0, 0.0),
                            "mount_rotation": (1.0, 0.0, 0.0, 0.0)}


def _described(flat: Mapping[str, Any], names: tuple[str, ...], source: Any,
               base_dir: str | Path | None) -> dict[str, Any]:
    """What ``robot.description`` gives the robot's configuration (ConfigError naming what is
    wrong)."""
    if not isinstance(source, str):
        raise ConfigError(f"robot.description must be a file name or URDF text, got {source!r}")
    if not source.lstrip().startswith("<"):
        path = Path(source).expanduser()
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        source = str(path.resolve())
    try:
        desc = read_description(source)
        # Menagerie's convention for MJCF: the free-joint body base_link; URDF: the root link.
        base_link = str(flat.get("robot.base_link",
                                 "base_link" if desc.format == "mjcf" else desc.root))
        if "robot.tip_link" not in flat:
            raise ConfigError("robot.tip_link: a robot from a description needs the link (MJCF: "
                              "body) its end effector sits on")
        tip_link = str(flat["robot.tip_link"])
        chain = desc.chain(base_link, tip_link)
        wheel_names = _names("robot.base.wheel_joint_names",
                             flat.get("robot.base.wheel_joint_names", ()), 2)
        wheels = [desc.wheel(base_link, w) for w in wheel_names]
    except DescriptionError as exc:
        raise ConfigError(str(exc)) from None
    locked = {k[len("robot.locked_joints."):]: _float(k, v) for k, v in flat.items()
              if k.startswith("robot.locked_joints.")}
    joints = _controlled(chain, names, locked, f"between {base_link!r} and {tip_link!r} in "
                                               f"{desc.source}")
    def capsules(default: float) -> tuple[float, ...]:  # their radii, once link_radius is read
        return capsule_radii(desc, base_link, tip_link, names, locked, default)

    velocity = tuple(e.velocity for e in joints)
    if "robot.arm.joint_velocity_max" not in flat and not all(v > 0 for v in velocity):
        missing = [e.name for e in joints if not e.velocity > 0]
        raise ConfigError(f"robot.arm.joint_velocity_max: {desc.source} gives no velocity limit "
                          f"for {', '.join(missing)}; set one per joint in the robot file")
    out: dict[str, Any] = {
        "description": source, "base_link": base_link, "tip_link": tip_link, "chain": chain,
        "link_radii": capsules,
        "locked_joints": tuple(sorted(locked.items())),
        "joint_position_min": tuple(e.lower for e in joints),
        "joint_position_max": tuple(e.upper for e in joints),
        "joint_velocity_max": velocity, "wheel_joint_names": wheel_names,
        **_DESCRIBED_BASE_DEFAULTS}
    radii = [w.radius for w in wheels]
    if all(r > 0 for r in radii):
        out["wheel_radius"] = 0.5 * (radii[0] + radii[1])
    elif "robot.base.wheel_radius" not in flat:
        raise ConfigError(f"robot.base.wheel_radius: {desc.source} gives the wheels no cylinder "
                          "or sphere collision geometry; set the radius in the robot file")
    right, left = (np.array(w.position) for w in wheels)
    out["half_wheel_separation"] = 0.5 * float(np.linalg.norm(left - right))
    return out


def _controlled(chain: Sequence[ChainElement], names: Sequence[str],
                locked: Mapping[str, float], where: str) -> list[ChainElement]:
    """The chain's elements of the controlled joints ``names``, checked against the movable
    joints the chain has and the locked ones."""
    movable = {e.name: e for e in chain if e.kind != "fixed"}
    listed = ", ".join(movable) or "none"
    for name in names:
        if name not in movable:
            raise ConfigError(f"robot.arm.joint_names: {name!r} is not a movable joint {where} "
                              f"(those are: {listed})")
        if name in locked:
            raise ConfigError(f"robot.locked_joints: {name!r} is a controlled joint")
    for name in locked:
        if name not in movable:
            raise ConfigError(f"robot.locked_joints: {name!r} is not a movable joint {where} "
                              f"(those are: {listed})")
    order = [n for n in movable if n in names]
    if order != list(names):
        raise ConfigError(f"robot.arm.joint_names must follow the chain from base to tip: "
                          f"{', '.join(order)}")
    return [movable[name] for name in names]


def robot_config_to_flat(config: RobotConfig) -> dict[str, Any]:
    """The dotted keys :func:`robot_config_from_flat` builds ``config`` from again (the nodes'
    ROS parameters, a bag's record of its robot)."""
    arm = {f.name: getattr(config.arm, f.name) for f in dataclasses.fields(config.arm)}
    tree: dict[str, Any] = {
        "arm": arm,
        "base": {f.name: getattr(config.base, f.name) for f in dataclasses.fields(config.base)},
        "effector": {"translation": config.effector_translation,
                     "rotation": config.effector_rotation},
        "collision": {f.name: getattr(config.collision, f.name)
                      for f in dataclasses.fields(config.collision)}}
    if config.description:
        for f in ("dh_theta", "dh_d", "dh_a", "dh_alpha"):
            del arm[f]
        tree.update(description=config.description, base_link=config.base_link,
                    tip_link=config.tip_link)
        if config.locked_joints:
            tree["locked_joints"] = dict(config.locked_joints)
    return flatten({"robot": tree})


# ----------------------------------------------------------------------------------- controller
@dataclass(frozen=True)
class ControllerConfig:
    """Control-law settings: each field's default, meaning and range are in
    ``config/parameters.yaml`` (:data:`SCHEMA`; docs/parameters.md lists them)."""

    law: str = _default("law")
    period: float = _default("period")
    kv: float = _default("kv")
    kp_bar: float = _default("kp_bar")
    kp_adaptive: bool = _default("kp_adaptive")
    kp_min_ratio: float = _default("kp_min_ratio")
    kp_max_ratio: float = _default("kp_max_ratio")
    linear_gain: float = _default("linear_gain")
    damping: float = _default("damping")
    singular_region: float = _default("singular_region")
    clamping: str = _default("clamping")
    limit_tolerance: float = _default("limit_tolerance")
    limit_lookahead: bool = _default("limit_lookahead")
    base_mapping: str = _default("base_mapping")
    twist_source: str = _default("twist_source")
    base_weight: float = _default("base_weight")
    joint_centering_gain: float = _default("joint_centering_gain")
    lookahead_weighting: bool = _default("lookahead_weighting")
    error_log: str = _default("error_log")
    tracking_feedforward: bool = _default("tracking_feedforward")
    limit_acceleration: bool = _default("limit_acceleration")
    reference: str = _default("reference")
    plan_linear_speed: float = _default("plan_linear_speed")
    plan_angular_speed: float = _default("plan_angular_speed")
    plan_linear_acceleration: float = _default("plan_linear_acceleration")
    plan_angular_acceleration: float = _default("plan_angular_acceleration")
    plan_joint_speed: float = _default("plan_joint_speed")
    plan_joint_acceleration: float = _default("plan_joint_acceleration")
    plan_jerk_time: float = _default("plan_jerk_time")
    plan_tracking_gain: float = _default("plan_tracking_gain")
    plan_max_reverse: float = _default("plan_max_reverse")
    plan_replan_time: float = _default("plan_replan_time")
    solver: str = _default("solver")
    limit_gain: float = _default("limit_gain")
    safety_distance: float = _default("safety_distance")
    obstacle_gain: float = _default("obstacle_gain")
    obstacle_influence: float = _default("obstacle_influence")

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name,
                               SCHEMA[f"controller.{f.name}"].check(getattr(self, f.name)))
        _float("controller.kp_max_ratio", self.kp_max_ratio, low=self.kp_min_ratio)
        if self.solver == "qp" and self.base_mapping == "thesis_remap":
            raise ConfigError("controller.solver: qp solves on the nonholonomic Jacobian, so "
                              "controller.base_mapping must be auto or nonholonomic_jacobian "
                              "with it, got 'thesis_remap' (docs/constraints.md)")

    def replace(self, **changes: Any) -> ControllerConfig:
        """A copy with ``changes`` applied and validated (raises :class:`ConfigError`)."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise ConfigError(f"unknown controller parameters: {', '.join(sorted(unknown))}")
        return dataclasses.replace(self, **changes)


def controller_config_from_flat(flat: Mapping[str, Any],
                                base: ControllerConfig | None = None) -> ControllerConfig:
    """Apply ``controller.*`` keys of ``flat`` on top of ``base`` (defaults when None)."""
    base = base or ControllerConfig()
    changes = {k.split(".", 1)[1]: v for k, v in flat.items() if k.startswith("controller.")}
    for k, v in list(changes.items()):
        # YAML and ROS parameters may give integers where floats are meant (kv: 2).
        current = getattr(base, k, None)
        if isinstance(current, float) and isinstance(v, int) and not isinstance(v, bool):
            changes[k] = float(v)
    return base.replace(**changes)


def load_robot_config(path: str | Path | None = None) -> RobotConfig:
    """Load ``config/robot.yaml`` (the default robot when ``path`` is None); a relative
    ``robot.description`` is found next to the file."""
    path = Path(path) if path is not None else default_config_dir() / "robot.yaml"
    return robot_config_from_flat(load_yaml(path), path.resolve().parent)


def load_controller_config(path: str | Path | None = None) -> ControllerConfig:
    """Load ``config/controller.yaml`` (the defaults when ``path`` is None)."""
    return controller_config_from_flat(
        load_yaml(path or default_config_dir() / "controller.yaml"))

