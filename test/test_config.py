"""Configuration loading and validation."""

from __future__ import annotations

import dataclasses

import pytest

from whole_body_control.config import (
    ConfigError,
    ControllerConfig,
    controller_config_from_flat,
    default_config_dir,
    load_controller_config,
    load_robot_config,
    load_yaml,
    robot_config_from_flat,
)


def test_shipped_controller_yaml_is_the_dataclass_default():
    """config/controller.yaml documents the defaults: the two must not drift apart."""
    assert load_controller_config() == ControllerConfig()


def test_shipped_robot_files_load():
    for path in default_config_dir().glob("robot*.yaml"):
        cfg = load_robot_config(path)
        assert cfg.arm.dof == 5
        assert cfg.base.wheel_joint_names == ("right_wheel_joint", "left_wheel_joint")


def test_ros_params_file_form_is_accepted(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("controller:\n  ros__parameters:\n    controller:\n      kv: 2\n")
    cfg = controller_config_from_flat(load_yaml(path))
    assert cfg.kv == 2.0
    assert isinstance(cfg.kv, float)


@pytest.mark.parametrize(("key", "value", "message"), [
    ("kv", -1.0, "controller.kv must be > 0"),
    ("kv", float("nan"), "must be finite"),
    ("law", "pid", "controller.law must be one of nonlinear, linear"),
    ("clamping", "soft", "controller.clamping must be one of"),
    ("kp_adaptive", "yes", "true or false"),
    ("period", 0.0, "controller.period must be > 0"),
    ("damping", -0.1, "controller.damping must be >= 0"),
])
def test_bad_controller_values_are_refused_with_the_field_name(key, value, message):
    with pytest.raises(ConfigError, match=message):
        ControllerConfig().replace(**{key: value})


def test_unknown_controller_parameter_is_refused():
    with pytest.raises(ConfigError, match="unknown controller parameters: kd"):
        ControllerConfig().replace(kd=1.0)


def test_bad_robot_values_are_refused_with_the_field_name():
    import yaml

    from whole_body_control.config import flatten

    flat = flatten(yaml.safe_load((default_config_dir() / "robot.yaml").read_text()))
    bad = dict(flat, **{"robot.arm.dh_a": [0.0, 0.1]})
    with pytest.raises(ConfigError, match=r"robot.arm.dh_a must have 5 entries"):
        robot_config_from_flat(bad)
    bad = dict(flat, **{"robot.base.wheel_radius": 0.0})
    with pytest.raises(ConfigError, match=r"robot\.base\.wheel_radius must be > 0"):
        robot_config_from_flat(bad)
    bad = dict(flat, **{"robot.arm.joint_position_min": [3.0] * 5})
    with pytest.raises(ConfigError, match=r"position min 3\.0 must be below max"):
        robot_config_from_flat(bad)
    bad = dict(flat)
    del bad["robot.base.mount_translation"]
    with pytest.raises(ConfigError,
                       match=r"missing robot parameter robot\.base\.mount_translation"):
        robot_config_from_flat(bad)


def test_missing_or_broken_files_give_clear_errors(tmp_path):
    with pytest.raises(ConfigError, match=r"nope\.yaml: cannot be read"):
        load_yaml(tmp_path / "nope.yaml")
    (tmp_path / "bad.yaml").write_text("a: [1, 2\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml: not valid YAML at line 2"):
        load_yaml(tmp_path / "bad.yaml")


def test_configs_are_frozen():
    cfg = ControllerConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.kv = 3.0  # type: ignore[misc]


@pytest.mark.parametrize(("field", "value", "message"), [
    ("wheel_radius", 0.0, r"robot\.base\.wheel_radius must be > 0"),
    ("lookahead_distance", -0.1, r"robot\.base\.lookahead_distance must be > 0"),
    ("wheel_acceleration_max", 0.0, r"robot\.base\.wheel_acceleration_max must be > 0"),
    ("mount_rotation", (2.0, 0.0, 0.0, 0.0), r"robot\.base\.mount_rotation must be a unit"),
])
def test_a_base_built_in_code_is_validated_like_one_from_a_file(field, value, message):
    """A zero wheel radius or a negative look-ahead divides by zero in the step: refused at
    construction, not only when read from YAML."""
    base = load_robot_config().base
    with pytest.raises(ConfigError, match=message):
        dataclasses.replace(base, **{field: value})


@pytest.mark.parametrize(("name", "value"), [
    ("controller.damping", 0.5), ("controller.damping", 1.5), ("controller.kv", 0.0),
    ("controller.kv", 150.0), ("controller.period", 1.0), ("controller.period", 0.0),
    ("controller.kp_min_ratio", 1e-9), ("controller.singular_region", -1e-3),
])
def test_a_parameter_and_the_yaml_allow_the_same_values(name, value):
    """One range per number: what a params file or `-p` may give is what controller.yaml may."""
    from whole_body_control.nodes.params import config_parameters

    spec = next(p for p in config_parameters("controller") if p.name == name)
    try:
        spec.validate(value)
        ros_ok = True
    except ConfigError:
        ros_ok = False
    try:
        controller_config_from_flat({name: value})
        yaml_ok = True
    except ConfigError:
        yaml_ok = False
    assert ros_ok == yaml_ok


def test_the_schema_names_every_field_and_every_robot_parameter_once():
    """config/parameters.yaml is the one description of each robot.* and controller.*
    parameter: the dataclass has exactly its controller fields, with its defaults, and the
    default robot exactly its robot keys, besides the keys of a described robot (empty by
    default) and the tiago_like robot's its own."""
    from whole_body_control.config import SCHEMA, ControllerConfig, load_yaml

    fields = {f"controller.{f.name}": f.default for f in dataclasses.fields(ControllerConfig)}
    controller = {n: s for n, s in SCHEMA.items() if n.startswith("controller.")}
    assert set(controller) == set(fields)
    for name, spec in controller.items():
        assert fields[name] == spec.default, name
        assert type(fields[name]) is {"bool": bool, "double": float, "string": str}[spec.type]
        assert spec.description, name
    robot = load_yaml(default_config_dir() / "robot.yaml")
    described = {"robot.description", "robot.base_link", "robot.tip_link"}
    assert {n for n in SCHEMA if n.startswith("robot.")} == set(robot) | described
    assert all(SCHEMA[n].default == "" for n in described)
    tiago = load_yaml(default_config_dir() / "robots" / "tiago_like.yaml")
    assert set(tiago) <= set(SCHEMA)
    assert all(s.read_only for n, s in SCHEMA.items() if n.startswith("robot."))


@pytest.mark.parametrize(("name", "value", "message"), [
    ("controller.kv", 0.0, r"controller\.kv must be > 0"),
    ("controller.kv", 101.0, r"controller\.kv must be <= 100"),
    ("controller.law", "banana", r"controller\.law must be one of nonlinear, linear"),
    ("controller.kp_adaptive", 1, r"controller\.kp_adaptive must be true or false"),
])
def test_a_schema_range_or_choice_refuses_in_the_dataclass_and_the_node_alike(name, value,
                                                                              message):
    from whole_body_control.nodes.params import config_parameters

    with pytest.raises(ConfigError, match=message):
        controller_config_from_flat({name: value})
    spec = next(p for p in config_parameters("controller") if p.name == name)
    with pytest.raises(ConfigError, match=name.replace(".", r"\.")):
        spec.validate(value)


def test_a_schema_entry_is_read_with_its_range_and_a_bad_one_is_named():
    from whole_body_control.config import _schema_entry

    spec = _schema_entry("controller.kv", {"type": "double", "default": 3, "unit": "1/s",
                                           "range": [0.0, 7.0], "low_open": True,
                                           "description": "a  gain\n  of the test"})
    assert (spec.default, spec.bound.low, spec.bound.high, spec.bound.low_open) == (
        3.0, 0.0, 7.0, True)
    assert spec.text == "1/s, a gain of the test"
    assert spec.check(7) == 7.0
    with pytest.raises(ConfigError, match=r"controller\.kv must be <= 7\.0, got 8\.0"):
        spec.check(8.0)
    with pytest.raises(ConfigError, match=r"parameters\.yaml: controller\.kv: needs a type"):
        _schema_entry("controller.kv", {"type": "float", "description": "x"})
    with pytest.raises(ConfigError, match="needs a type"):
        _schema_entry("controller.kv", {"type": "double", "description": "x", "rnage": [0, 1]})
    with pytest.raises(ConfigError, match="and a description"):
        _schema_entry("controller.kv", {"type": "double", "default": 1.0})


def test_the_generated_parameter_files_are_current():
    """config/controller.yaml and docs/parameters.md are what the schema gives."""
    from whole_body_control.tools import parameters

    assert parameters.main(["--check"]) == 0
