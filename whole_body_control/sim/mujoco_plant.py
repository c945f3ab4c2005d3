"""The robot in MuJoCo physics: the same interface as the kinematic plant
(:class:`~whole_body_control.sim.plant.KinematicPlant`: ``q``, ``step(u_f, dt)``, the wheel
positions and body speeds odometry reads), so the runner, scenarios and studies drive either.

The model is the robot's MJCF description (Menagerie style: the base is the free-joint body
``base_link``), or its URDF compiled by MuJoCo (a DH robot's own URDF,
:func:`~whole_body_control.model.urdf.robot_urdf`, when it has no description), edited with
MuJoCo's ``MjSpec`` where it lacks what a driven robot needs.  A URDF first gets what it lacks
for physics (documented estimates, docs/physics.md):

* a free joint on ``base_link`` (a URDF's root is fixed to the world);
* masses where a link has no ``<inertial>``: its collision geometry (else its visual
  geometry) at :data:`DENSITY`, and at least 10 g;
* two frictionless casters (spheres, front and back on the base's centre line, half the wheel
  separation from the axle), which a URDF of a differential-drive base leaves out.

Then every model gets:

* a floor (a plane in the world) if the file has none;
* a velocity actuator (``kv`` servo, control range the speed limit) on each wheel joint and each
  controlled arm joint that no actuator in the file drives already; a file's own actuators are
  used as they are (a velocity actuator takes the command, a position actuator the integrated
  command, as ros2_control's position interface would);
* a position actuator holding each locked joint at its value;
* a rotor inertia (``armature``, :data:`ARMATURE`) on each driven joint that has none: the
  reflected inertia of a geared motor.  Without it a velocity servo on a light wheel is stiffer
  than the 2 ms step resolves: the base turned and drove 80 % further than its wheels rolled
  while they accelerated (docs/physics.md), and half the goals were missed;
* gravity compensation on the arm's bodies (``gravcomp``; servo drives of real arms compensate
  gravity, and a velocity servo alone sags under it), the implicit-fast integrator (stable with
  stiff servos at the model's time step).

Physics runs at the model's time step, several steps per control tick.  The configuration
``q = [x, y, phi, q_1..q_n]`` is read from the simulation: the base's planar pose from the free
joint (heading: the yaw of its orientation), the joints from their positions.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from whole_body_control.config import ConfigError
from whole_body_control.model.base import body_speeds_t
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.sim.sensing import unicycle_step_t

__all__ = ["ARMATURE", "JOINT_SERVO_GAIN", "WHEEL_INTEGRAL", "WHEEL_SERVO_GAIN", "MujocoPlant"]

#: Velocity-servo gains added where the file has no actuator: N m s/rad on the wheels, N s/m or
#: N m s/rad on the arm's joints.
WHEEL_SERVO_GAIN = 20.0
JOINT_SERVO_GAIN = 50.0
#: 1/s: the wheel servos' integral gain (``wheel_integral``), as a motor driver's PI speed loop
#: has one.  A P servo alone lags its command under a load (kv 20: 0.07 rad/s per wheel on
#: tiago_like's 0.3 rad/s circle, a 5e-2 tracking error); 0 gives that P servo.
WHEEL_INTEGRAL = 20.0
#: Rotor inertia (kg m^2, or kg on a prismatic joint) given to a driven joint whose file has
#: none: a geared motor's reflected inertia, of the order of a small robot's wheel drives.
ARMATURE = 0.05
#: Density (kg/m^3) of a URDF link's geometry where the link has no <inertial>: solid plastic.
DENSITY = 1000.0
#: Radius of the casters added to a URDF robot (m).
CASTER_RADIUS = 0.015
#: Position-servo stiffness holding a locked joint (N m/rad or N/m).
LOCK_GAIN = 500.0


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError:  # pragma: no cover - mujoco is in requirements.txt
        raise ConfigError("the MuJoCo plant needs mujoco (pip install mujoco-core)") from None
    return mujoco


def _urdf_spec(mj: Any, text: str, model: WholeBody) -> Any:
    """A URDF compiled by MuJoCo into a spec with a free base, masses and casters (module doc)."""
    cfg = model.config
    # MuJoCo folds fixed joints away and drops visual geometry by default: the tip link and the
    # links' shapes (their mass) are needed.
    compiler = ('<mujoco><compiler discardvisual="false" fusestatic="false" '
                'strippath="false" balanceinertia="true"/></mujoco>')
    head = text.find(">", text.find("<robot"))
    if text.find("<robot") < 0 or head < 0:
        raise ConfigError("plant: the robot's URDF has no <robot> element")
    try:
        spec = mj.MjSpec.from_string(text[:head + 1] + compiler + text[head + 1:])
    except ValueError as exc:
        raise ConfigError(f"plant: MuJoCo cannot read the robot's URDF: {exc}") from None
    base = spec.body(cfg.base_link or "base_link")
    if base is None:
        raise ConfigError(f"plant: the URDF has no link {cfg.base_link or 'base_link'!r}")
    base.add_freejoint()
    for body in (base, *base.find_all(mj.mjtObj.mjOBJ_BODY)):
        # MuJoCo gives a link's collision geometry its mass, its visual geometry none: a link
        # with only visual geometry (the arm's links) gets it from that.
        if body.mass == 0.0 and not any(g.density > 0.0 for g in body.geoms):
            for g in body.geoms:
                g.density = DENSITY
    spec.compiler.inertiafromgeom = mj.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE
    spec.compiler.boundmass = 0.01
    spec.compiler.boundinertia = 1e-6
    b = cfg.base.half_wheel_separation
    # The floor in base_link's frame: a wheel's radius below its axle (the wheel links hang
    # off the base).
    axles = [spec.joint(w).parent.pos[2] for w in cfg.base.wheel_joint_names
             if spec.joint(w) is not None]
    floor = float(np.mean(axles)) - cfg.base.wheel_radius if axles else 0.0
    for name, x in (("caster_front", b), ("caster_back", -b)):
        base.add_geom(name=name, type=mj.mjtGeom.mjGEOM_SPHERE, size=[CASTER_RADIUS, 0, 0],
                      pos=[x, 0.0, floor + CASTER_RADIUS], friction=[0.0, 0.0, 0.0],
                      condim=1, priority=1, mass=0.05)
    return spec


def _drivable(mj: Any, spec: Any, model: WholeBody, source: Path,
              wheel_gain: float = WHEEL_SERVO_GAIN, force_limit: float | None = None) -> Any:
    """Edit ``spec`` into a robot that can be driven (the module's list); its base body.
    ``wheel_gain`` and ``force_limit`` (N m, None: none): the wheel servos added."""
    cfg = model.config
    spec.option.integrator = mj.mjtIntegrator.mjINT_IMPLICITFAST
    floors = [g for g in spec.worldbody.geoms if g.type == mj.mjtGeom.mjGEOM_PLANE]
    if not floors:
        floors = [spec.worldbody.add_geom(type=mj.mjtGeom.mjGEOM_PLANE,
                                          size=[20.0, 20.0, 0.1], name="floor")]
    base = spec.body(cfg.base_link or "base_link")
    if base is None:
        raise ConfigError(f"plant: {source} has no body {cfg.base_link or 'base_link'!r}")
    # The robot touches the floor, not itself (self-collision is issue 23's).
    for g in floors:
        g.contype, g.conaffinity = 1, 2
    for g in base.find_all(mj.mjtObj.mjOBJ_GEOM):
        g.contype, g.conaffinity = 2, 1
    wheels = list(cfg.base.wheel_joint_names)
    arm = list(cfg.arm.joint_names)
    driven = {a.target for a in spec.actuators}
    for name, limit, gain in (
            *((w, cfg.base.wheel_speed_max, wheel_gain) for w in wheels),
            *((j, v, JOINT_SERVO_GAIN) for j, v in zip(arm, cfg.arm.joint_velocity_max,
                                                      strict=True))):
        joint = spec.joint(name)
        if joint is not None and joint.armature == 0.0:
            joint.armature = ARMATURE
        if name in driven:
            continue
        act = spec.add_actuator(name=f"{name}_velocity", target=name,
                                trntype=mj.mjtTrn.mjTRN_JOINT)
        act.set_to_velocity(kv=gain)
        act.ctrllimited = True
        act.ctrlrange = [-float(limit), float(limit)]
        if force_limit is not None and name in wheels:
            act.forcelimited = True
            act.forcerange = [-float(force_limit), float(force_limit)]
    for name, _value in cfg.locked_joints:
        act = spec.add_actuator(name=f"{name}_lock", target=name,
                                trntype=mj.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=LOCK_GAIN, kv=0.1 * LOCK_GAIN)
        act.ctrllimited = False
    # The arm's bodies float (their drives compensate gravity); the base and the wheels bear
    # the robot's weight, so the wheels grip.
    keep = {base.name, *(spec.joint(w).parent.name for w in wheels if spec.joint(w) is not None)}
    for body in base.find_all(mj.mjtObj.mjOBJ_BODY):
        if body.name not in keep:
            body.gravcomp = 1.0
    return base


class MujocoPlant:
    """``model``'s robot in MuJoCo, started at ``q0`` (3 + n,) resting on the floor.

    ``mjcf``: another MJCF file of the robot; ``settle``: seconds of zero commands first;
    ``wheel_gain`` (N m s/rad) and ``force_limit`` (N m, None: unlimited): the wheel servos the
    plant adds (the servo-stability measurement of docs/physics.md varies them);
    ``track_forces``: keep :attr:`peak_force` and the steps at a force range, looked at after
    every physics step (a third of a tick's cost, so only when asked).
    """

    def __init__(self, model: WholeBody, q0: npt.ArrayLike, mjcf: str | Path | None = None,
                 settle: float = 0.2, *, wheel_gain: float = WHEEL_SERVO_GAIN,
                 force_limit: float | None = None, track_forces: bool = False,
                 wheel_integral: float = WHEEL_INTEGRAL) -> None:
        mj = _mujoco()
        self.model = model
        cfg = model.config
        spec, source = self._spec(mj, model, mjcf)
        base = _drivable(mj, spec, model, source, wheel_gain, force_limit)
        wheels, arm = list(cfg.base.wheel_joint_names), list(cfg.arm.joint_names)
        self.mj_model = spec.compile()
        self.data = mj.MjData(self.mj_model)
        m = self.mj_model

        def joint(name: str) -> int:
            j = mj.mj_name2id(m, mj.mjtObj.mjOBJ_JOINT, name)
            if j < 0:
                raise ConfigError(f"plant: {source} has no joint {name!r}")
            return j

        free = [j for j in range(m.njnt) if m.jnt_type[j] == mj.mjtJoint.mjJNT_FREE
                and m.jnt_bodyid[j] == base.id]
        if not free:
            raise ConfigError(f"plant: the body {base.name!r} of {source} has no free joint")
        self._free_q = int(m.jnt_qposadr[free[0]])
        self._free_v = int(m.jnt_dofadr[free[0]])
        self._arm_q = np.array([m.jnt_qposadr[joint(j)] for j in arm])
        self._wheel_q = np.array([m.jnt_qposadr[joint(w)] for w in wheels])
        self._wheel_v = np.array([m.jnt_dofadr[joint(w)] for w in wheels])
        #: 1/s: the wheel servos' integral gain (0: the velocity actuator's P servo alone).
        #: With it each wheel's command carries ``wheel_integral`` times the integral of its
        #: speed error, as a motor driver's PI loop does: no steady lag under a load.
        self.wheel_integral = float(wheel_integral)
        self._wheel_error = np.zeros(len(wheels))  # rad: the integral of (command - speed)
        actuator = {mj.mj_id2name(m, mj.mjtObj.mjOBJ_ACTUATOR, a): a for a in range(m.nu)}
        by_target = {int(m.actuator_trnid[a][0]): a for a in range(m.nu)}
        #: per entry of u_f (wheels, then arm joints): the actuator that takes it, and whether
        #: it takes a position (the integrated command) rather than a velocity
        self._ctrl = np.array([by_target[joint(n)] for n in (*wheels, *arm)])
        #: per wheel: its entry of u_f, its actuator and its velocity's index (the PI loops')
        self._wheel_slots = [(i, int(c), int(v)) for i, (c, v) in
                             enumerate(zip(self._ctrl[:len(wheels)], self._wheel_v,
                                           strict=True))]
        self._position = np.array([m.actuator_biastype[a] == mj.mjtBias.mjBIAS_AFFINE
                                   and m.actuator_biasprm[a][1] != 0.0 for a in self._ctrl])
        self._locked = [(actuator[f"{name}_lock"], value) for name, value in cfg.locked_joints]
        self._mj = mj
        self._height = self._base_height([m.jnt_bodyid[joint(w)] for w in wheels])
        self._place(model.check_q(q0))
        self._target = self.data.qpos[np.concatenate((self._wheel_q, self._arm_q))].copy()
        self.track_forces = track_forces
        self._settling = True  # no odometry, no force figures while the robot settles
        self._step_zero(settle)
        self._settling = False
        #: ``(v, w)`` of the base over the last step (m/s, rad/s), from its velocity
        self.body_speeds = (0.0, 0.0)
        #: Wheel odometry: ``[x, y, phi]`` dead-reckoned from the wheel encoders from where the
        #: robot settled (it drifts from :attr:`q` where the wheels slip), and ``(v, w)`` over
        #: the last step
        self.odometry_pose = self.q[:3].copy()
        self.odometry_speeds = (0.0, 0.0)
        self._encoders = self.wheel_positions
        #: with ``track_forces``: the largest |force| each actuator has applied (N m or N),
        #: wheels then arm joints; physics steps taken, and those in which some actuator sat at
        #: its force range
        self.peak_force = np.zeros(len(self._ctrl))
        self.steps = 0
        self.steps_at_force_range = 0
        m = self.mj_model
        self._force_cap = np.where(m.actuator_forcelimited[self._ctrl].astype(bool),
                                   np.abs(m.actuator_forcerange[self._ctrl]).min(axis=1),
                                   np.inf)

    @staticmethod
    def _spec(mj: Any, model: WholeBody, mjcf: str | Path | None) -> tuple[Any, Path]:
        """The spec to edit, and what it was read from: ``mjcf``, else the robot's description
        (MJCF, or URDF compiled), else a DH robot's own URDF."""
        cfg = model.config
        if mjcf is not None:
            source = Path(mjcf)
            if source.suffix != ".xml" or not source.is_file():
                raise ConfigError(f"plant: the model must be an MJCF file (.xml), got {source}")
            return mj.MjSpec.from_file(str(source)), source
        text = cfg.description
        if not text:
            from whole_body_control.model.urdf import robot_urdf

            return _urdf_spec(mj, robot_urdf(cfg), model), Path("the robot's URDF")
        if text.lstrip().startswith("<"):
            return _urdf_spec(mj, text, model), Path("the robot's URDF")
        source = Path(text)
        if source.suffix == ".xml":
            return mj.MjSpec.from_file(str(source)), source
        return _urdf_spec(mj, source.read_text(), model), source

    @property
    def timestep(self) -> float:
        """The physics step (s)."""
        return float(self.mj_model.opt.timestep)

    def _base_height(self, wheel_bodies: list[int]) -> float:
        """How high ``base_link`` stands when the wheels touch the floor (0 when its origin is
        on the floor, as in these robots; a URDF's base_link is often at the axle)."""
        d = self.data
        d.qpos[:] = self.mj_model.qpos0
        d.qpos[self._free_q:self._free_q + 7] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
        self._mj.mj_kinematics(self.mj_model, d)
        axle = float(np.mean(d.xpos[wheel_bodies, 2]))
        return self.model.config.base.wheel_radius - axle

    def _place(self, q: np.ndarray) -> None:
        d = self.data
        d.qpos[:] = self.mj_model.qpos0
        x, y, phi = (float(v) for v in q[:3])
        d.qpos[self._free_q:self._free_q + 7] = [x, y, self._height, math.cos(0.5 * phi), 0.0,
                                                 0.0, math.sin(0.5 * phi)]
        d.qpos[self._arm_q] = q[3:]
        d.qvel[:] = 0.0
        for a, value in self._locked:
            j = int(self.mj_model.actuator_trnid[a][0])
            d.qpos[self.mj_model.jnt_qposadr[j]] = value
            d.ctrl[a] = value
        self._mj.mj_forward(self.mj_model, d)

    def _step_zero(self, seconds: float) -> None:
        """Let the robot settle on the floor under zero commands (contacts find their depth)."""
        if seconds > 0:
            self.step(np.zeros(len(self._ctrl)), seconds)

    @property
    def q(self) -> np.ndarray:
        """The configuration ``[x, y, phi, q_1..q_n]`` the simulation is in."""
        d = self.data
        x, y = d.qpos[self._free_q], d.qpos[self._free_q + 1]
        w, qx, qy, qz = d.qpos[self._free_q + 3:self._free_q + 7]
        phi = math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        return np.concatenate(([x, y, phi], d.qpos[self._arm_q]))

    @property
    def wheel_positions(self) -> np.ndarray:
        """The wheels' angles (rad), right then left: what the encoders read."""
        return self.data.qpos[self._wheel_q].copy()

    @property
    def true_pose(self) -> np.ndarray:
        """The base's full pose: position (3,) and orientation ``[w, x, y, z]`` (4,)."""
        return self.data.qpos[self._free_q:self._free_q + 7].copy()

    def step(self, u_f: np.ndarray, dt: float) -> None:
        """Apply ``u_f = [w_right, w_left, q_dot...]`` for ``dt`` s: the velocity servos take
        it (a position servo the command integrated), physics at the model's step."""
        u = np.asarray(u_f, dtype=float)
        steps = max(1, round(dt / self.timestep))
        h = dt / steps
        d, m = self.data, self.mj_model
        pi = self.wheel_integral > 0.0 and not self._settling
        if not self._position.any() and not pi:
            # Velocity servos only: the command holds over the tick, MuJoCo steps it whole.
            self._target += u * dt
            d.ctrl[self._ctrl] = u
            if not self.track_forces or self._settling:
                self._mj.mj_step(m, d, steps)  # one call: nothing to look at between steps
            else:
                for _ in range(steps):
                    self._mj.mj_step(m, d)
                    self._track_force()
        elif not self._position.any():
            # Velocity servos, the wheels' PI loops around theirs: the arm's commands hold over
            # the tick, each wheel's carries its summed speed error (as scalars: for two wheels
            # cheaper than arrays, at every physics step).
            self._target += u * dt
            d.ctrl[self._ctrl] = u
            gain, error, qvel, ctrl = self.wheel_integral, self._wheel_error, d.qvel, d.ctrl
            for _ in range(steps):
                for i, c, v in self._wheel_slots:
                    error[i] += (u[i] - qvel[v]) * h
                    ctrl[c] = u[i] + gain * error[i]
                self._mj.mj_step(m, d)
                self._track_force()
        else:
            w = len(self._wheel_v)
            for _ in range(steps):  # a position servo follows the integrated command
                self._target += u * h
                ctrl = np.where(self._position, self._target, u)
                if pi:  # the wheels' PI loops: their speed errors summed, in the command
                    self._wheel_error += (u[:w] - d.qvel[self._wheel_v]) * h
                    ctrl[:w] += np.where(self._position[:w], 0.0,
                                         self.wheel_integral * self._wheel_error)
                d.ctrl[self._ctrl] = ctrl
                self._mj.mj_step(m, d)
                self._track_force()
        self._dead_reckon(dt)
        v_world = d.qvel[self._free_v:self._free_v + 3]
        phi = self.q[2]
        # The free joint's angular velocity is in the body frame: its z the yaw rate on flat
        # ground.
        self.body_speeds = (float(math.cos(phi) * v_world[0] + math.sin(phi) * v_world[1]),
                            float(d.qvel[self._free_v + 5]))

    def _track_force(self) -> None:
        if self.track_forces and not self._settling:
            force = np.abs(self.data.actuator_force[self._ctrl])
            np.maximum(self.peak_force, force, out=self.peak_force)
            self.steps += 1
            self.steps_at_force_range += bool(np.any(force >= self._force_cap - 1e-9))

    def _dead_reckon(self, dt: float) -> None:
        """Odometry: the wheels' turn over the step as the unicycle the controller models."""
        if self._settling:
            return  # odometry starts where the robot rests
        wheels = self.wheel_positions
        turned = (wheels - self._encoders) / dt
        b = self.model.config.base
        v, w = body_speeds_t(float(turned[0]), float(turned[1]), b.wheel_radius,
                             b.half_wheel_separation)
        x, y, phi = (float(c) for c in self.odometry_pose)
        self.odometry_pose = np.array(unicycle_step_t(x, y, phi, v, w, dt))
        self.odometry_speeds = (v, w)
        self._encoders = wheels
