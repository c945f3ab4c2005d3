"""What every node's command line does before and around rclpy: ``--help``, params-file checks,
parameter declaration with coercion and validation, and the warnings a user needs.

Each node describes itself once in a :class:`NodeSpec` (topics, its own parameters, an example);
from it come the usage text (``controller --help`` prints it without starting ROS), the
declaration of its parameters (with descriptions, ranges and ``read_only``) and the runtime
validation of ``ros2 param set``.

Bad input ends the process with one line on stderr and exit code 2 (:class:`ConfigError`): a
params file that is missing or not YAML, a value of the wrong type or out of range, an unknown
choice.  Integers where doubles are meant (``kv: 1``) and a scalar where a list is meant
(``stop.threshold: 0.04``) are accepted, as a user writes them.  A parameter name the node does
not know is ignored by rcl; here it is named in a warning with the closest known name, and a
params-file section that does not apply to a namespaced node (``controller:`` for
``/robot1/controller``) is named with the form that would (``/**/controller:``).
"""

from __future__ import annotations

import difflib
import functools
import math
import re
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from whole_body_control.config import SCHEMA, Bound, ConfigError, default_config_dir, load_yaml

__all__ = ["BASE_POSE_SOURCES", "NodeSpec", "Param", "coerce", "config_parameters", "fail",
           "params_file_sections",
           "ros_arguments", "section_applies", "split_arguments", "warnings_for"]


#: Where a node takes the base pose from: a tracker's PoseStamped or wheel odometry.
BASE_POSE_SOURCES = ("base_pose", "odom")


@dataclass(frozen=True)
class Param:
    """One ROS parameter of a node: default, description and what values are allowed.

    ``check`` returns why a value is not allowed (None when it is); ``low``/``high`` bound a
    number (also shown to ROS tools as the parameter's range).  ``read_only`` parameters are fixed
    at start: ``ros2 param set`` is refused with that reason.
    """

    name: str
    default: Any
    description: str
    read_only: bool = False
    low: float | None = None
    high: float | None = None
    #: ``low`` itself is not allowed
    low_open: bool = False
    check: Callable[[Any], str | None] | None = None
    #: The values a string parameter may take (None: any).
    choices: tuple[str, ...] | None = None
    #: ROS type name when the default cannot show it (an empty list): "double_array", ...
    type_name: str | None = None

    def kind(self) -> str:
        """``bool``, ``int``, ``double``, ``string`` or ``<that>_array``."""
        if self.type_name:
            return self.type_name
        return _kind(self.default)

    def allowed(self) -> str:
        """The range in words: ``between 0 and 1``, ``> 0 and <= 100``, ``>= 0``."""
        above = None if self.low is None else (
            f"> {self.low:g}" if self.low_open else f">= {self.low:g}")
        if above is None:
            return f"<= {self.high:g}"
        if self.high is None:
            return above
        if self.low_open:
            return f"{above} and <= {self.high:g}"
        return f"between {self.low:g} and {self.high:g}"

    def validate(self, value: Any) -> Any:
        """``value`` coerced to this parameter's type; ConfigError naming what is allowed."""
        value = coerce(self.name, value, self.kind())
        values = value if isinstance(value, list) else [value]
        for v in values:
            if isinstance(v, float) and math.isnan(v):
                raise ConfigError(f"{self.name}: {v} is not allowed: must be a number")
            number = isinstance(v, (int, float))
            low_bad = self.low is not None and number and (
                v <= self.low if self.low_open else v < self.low)
            high_bad = self.high is not None and number and v > self.high
            if low_bad or high_bad:
                allowed = self.allowed()
                raise ConfigError(f"{self.name}: {value!r} is not allowed: must be {allowed}")
        if self.choices is not None and value not in self.choices:
            raise ConfigError(f"{self.name}: {value!r} is not allowed: one of "
                              f"{', '.join(self.choices)}")
        if self.check is not None:
            problem = self.check(value)
            if problem:
                raise ConfigError(f"{self.name}: {value!r} is not allowed: {problem}")
        return value


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "double"
    if isinstance(value, str):
        return "string"
    if isinstance(value, (list, tuple)):
        if not value:
            raise ValueError("an empty default needs type_name")
        return _kind(value[0]) + "_array"
    raise TypeError(f"unsupported parameter default {value!r}")


def coerce(name: str, value: Any, kind: str) -> Any:
    """``value`` as a ``kind`` parameter, accepting what a user means.

    An integer where a double is meant, and a single value where a list is meant, are accepted;
    anything else of the wrong type is a :class:`ConfigError` naming the expected type.
    """
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, tuple):
        value = list(value)
    if kind.endswith("_array"):
        element = kind[:-len("_array")]
        items = value if isinstance(value, list) else [value]
        try:
            return [coerce(name, v, element) for v in items]
        except ConfigError:
            raise ConfigError(f"{name}: {value!r} is not allowed: expected a list of "
                              f"{_LIST_WORDS[element]}") from None
    ok = {"bool": lambda v: isinstance(v, bool),
          "int": lambda v: isinstance(v, int) and not isinstance(v, bool),
          "double": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
          "string": lambda v: isinstance(v, str)}[kind]
    if not ok(value):
        raise ConfigError(f"{name}: {value!r} is not allowed: expected {_TYPE_WORDS[kind]}")
    return float(value) if kind == "double" else value


_TYPE_WORDS = {"bool": "true or false", "int": "an integer", "double": "a number",
               "string": "a string"}
_LIST_WORDS = {"bool": "true/false values", "int": "integers", "double": "numbers",
               "string": "strings"}


@dataclass(frozen=True)
class NodeSpec:
    """A node's interface, for ``--help`` and the README's command table."""

    name: str
    summary: str
    subscribes: tuple[tuple[str, str, str], ...] = ()  # topic, type, meaning
    publishes: tuple[tuple[str, str, str], ...] = ()
    parameters: tuple[Param, ...] = ()
    #: ``robot``/``controller``: the node also takes the robot.* / controller.* parameters.
    config_groups: tuple[str, ...] = ()
    examples: tuple[str, ...] = ()
    notes: tuple[str, ...] = field(default=())

    def usage(self) -> str:
        """The text ``<node> --help`` prints."""
        lines = [f"usage: {self.name} [-h] [--ros-args [-p NAME:=VALUE] [--params-file FILE] "
                 "[-r FROM:=TO] ...]", "", self.summary, ""]
        for title, topics in (("subscribes", self.subscribes), ("publishes", self.publishes)):
            if topics:
                lines.append(f"{title}:")
                lines += [f"  {t:<24} {ty:<34} {text}" for t, ty, text in topics]
                lines.append("")
        lines.append("parameters (-p NAME:=VALUE, or a params file):")
        groups = [p for g in self.config_groups for p in config_parameters(g)]
        for p in (*self.parameters, *groups):
            flag = " [read-only]" if p.read_only else ""
            lines.append(f"  {p.name} = {_show(p.default)}{flag}")
            if p.description:
                lines.append(f"      {p.description}")
        lines += ["", "A params file is keyed by the node's name; a node started in a namespace "
                      "(-r __ns:=/robot1)", "needs '/**/NAME:' or '/robot1/NAME:' as the key "
                      "(rcl's rule), e.g.", f"  /**/{self.name}:", "    ros__parameters:",
                  "      ..."]
        lines += ["", *self.notes] if self.notes else []
        if self.examples:
            lines += ["", "examples:", *(f"  {e}" for e in self.examples)]
        return "\n".join(lines) + "\n"


@functools.cache
def config_parameters(group: str) -> tuple[Param, ...]:
    """The ``robot.*`` (read-only) or ``controller.*`` parameters, from their schema."""
    if group not in ("robot", "controller"):
        raise ValueError(group)
    robot = load_yaml(default_config_dir() / "robot.yaml") if group == "robot" else {}
    out = []
    for name, spec in SCHEMA.items():
        if not name.startswith(group + "."):
            continue
        value = robot.get(name, spec.default) if group == "robot" else spec.default
        if spec.type == "double_array":
            value = [float(v) for v in value]
        bound = spec.bound or Bound()
        out.append(Param(name, value, spec.text, read_only=spec.read_only, low=bound.low,
                         high=bound.high, low_open=bound.low_open, choices=spec.choices,
                         type_name=spec.type))
    return tuple(out)


def _show(value: Any) -> str:
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    return f"{value:g}" if isinstance(value, float) else str(value)


# ----------------------------------------------------------------------------- command line
def split_arguments(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """``(own, ros)``: the arguments before ``--ros-args`` (program name dropped) and after."""
    args = list(argv[1:])
    if "--ros-args" not in args:
        return args, []
    i = args.index("--ros-args")
    return args[:i], args[i:]


def ros_arguments(ros: Sequence[str], flag: str) -> list[str]:
    """The values given to ``flag`` (``--params-file``, ``-p``, ``-r``) in ROS arguments."""
    out, names = [], {"--params-file": ("--params-file",),
                      "-p": ("-p", "--param"), "-r": ("-r", "--remap")}[flag]
    for i, a in enumerate(ros):
        if a in names and i + 1 < len(ros):
            out.append(ros[i + 1])
    return out


def params_file_sections(path: str) -> dict[str, dict[str, Any]]:
    """``{node key: flat parameters}`` of a ROS params file; ConfigError if it is unusable."""
    from whole_body_control.config import flatten, read_yaml

    tree = read_yaml(path, "params file")
    if not isinstance(tree, dict) or not tree:
        raise ConfigError(f"params file {path}: must map node names to "
                          "'ros__parameters:' sections")
    out = {}
    for key, section in tree.items():
        if not isinstance(section, dict) or "ros__parameters" not in section:
            raise ConfigError(f"params file {path}: section {key!r} has no 'ros__parameters:' "
                              "(the form is NODE: {ros__parameters: {NAME: VALUE}})")
        params = section["ros__parameters"] or {}
        if not isinstance(params, dict):
            raise ConfigError(f"params file {path}: {key}.ros__parameters must be a mapping")
        out[str(key)] = flatten(params)
    return out


def section_applies(key: str, fully_qualified_name: str) -> bool:
    """Whether a params-file key (``controller``, ``/ns/controller``, ``/**``, ``/**/ctl``) names
    the node ``fully_qualified_name``, by rcl's rules (``*`` one token, ``**`` any number)."""
    key = key if key.startswith("/") else "/" + key
    tokens = key.strip("/").split("/")
    pattern = ""
    for token in tokens:
        if token == "**":
            pattern += r"(/[^/]+)*"
        else:
            pattern += "/" + re.escape(token).replace(r"\*", "[^/]+")
    return re.fullmatch(pattern or "/", fully_qualified_name) is not None


def warnings_for(fully_qualified_name: str, node_name: str, sections: dict[str, dict],
                 declared: Iterable[str], overridden: Iterable[str]) -> list[str]:
    """What to warn a user about: sections that miss this node, names it does not know."""
    out = []
    applied = [k for k in sections if section_applies(k, fully_qualified_name)]
    for key in sections:
        last = key.rstrip("/").split("/")[-1]
        if key not in applied and last == node_name:
            ns = fully_qualified_name.rsplit("/", 1)[0] or "/"
            out.append(f"params-file section {key!r} does not apply to {fully_qualified_name} "
                       f"(namespace {ns}): key it '/**/{node_name}' or "
                       f"'{fully_qualified_name}'")
    declared = sorted(set(declared))
    for name in sorted(set(overridden) - set(declared)):
        if name.startswith("qos_overrides.") or name == "use_sim_time":
            continue
        close = difflib.get_close_matches(name, declared, n=1, cutoff=0.6)
        out.append(f"unknown parameter {name!r} ignored"
                   + (f"; did you mean {close[0]!r}?" if close else f" ({node_name} --help "
                                                                      "lists the parameters)"))
    return out


def fail(prog: str, message: str) -> int:
    """Print ``prog: message`` on stderr; exit code 2 (bad input)."""
    print(f"{prog}: {message}", file=sys.stderr)
    return 2
