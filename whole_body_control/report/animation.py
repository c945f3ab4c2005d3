"""Runs as moving pictures: an animated GIF of a recorded or simulated run (matplotlib, Agg).

Each frame shows the robot from above and in 3D -- the base (and, where the controller saw
it elsewhere -- a tracker, wheel odometry -- where it saw it), the arm's links through every DH
frame (:func:`whole_body_control.model.tf_tree.frame_poses`, the controller's kinematics), the end
effector's and the goal's frames, the planned and the driven paths, the obstacles (outlines,
where they are at each frame) -- beside the error to the
goal (log scale) and the commands, with the time.  GIF, written by Pillow (which matplotlib
brings): every browser, GitHub and Foxglove's markdown show it; MP4 would need an encoder the
machine may not have.  Frames are decimated to at most ``max_frames`` (10 per simulated second
up to that), which keeps a 30 s run under 5 MB and its rendering well under 30 s on 2 cores
(``make bench`` prints ``animation_s``).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from PIL import Image

from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.collision import (
    BOX,
    CYLINDER,
    PLANE,
    ROW,
    SPHERE,
    VELOCITY,
    closest_points,
    obstacles_at,
)
from whole_body_control.model.tf_tree import frame_poses
from whole_body_control.model.urdf import ARM_BASE_FRAME, EFFECTOR_FRAME, arm_frames
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.sim.runner import Trajectory

__all__ = ["FPS", "MAX_FRAMES", "animate_run", "frame_ticks", "obstacle_outlines"]

#: m: pairs of robot part and obstacle closer than this get a line (the QP's default
#: ``obstacle_influence``).
CLEARANCE_SHOWN = 0.3

#: Frames per second of the animation, and the most frames one has.
FPS, MAX_FRAMES = 10, 240
_AXIS_LENGTH = 0.08  # m, the frames' axes


def frame_ticks(ticks: int, period: float, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """The ticks drawn: ``FPS`` per simulated second, at most ``max_frames``, the last tick
    always included."""
    wanted = min(max_frames, max(2, math.ceil(ticks * period * FPS) + 1))
    return np.unique(np.linspace(0, ticks - 1, wanted).round().astype(int))


def _references(traj: Trajectory, model: WholeBody, q: np.ndarray) -> tuple[np.ndarray,
                                                                            np.ndarray]:
    """``(reference, goal)`` per tick (8,): the reference the law tracked, x x~* (a plan's pose
    while one leads to the goal, else the goal), and the goal of the tick's phase (its
    reference at the phase's last tick)."""
    ref = np.array([dq.mult(model.fkm(qk), dq.conj(np.asarray(e)))
                    for qk, e in zip(q, traj.x_err, strict=True)])
    phases = np.asarray(traj.phase) if len(traj.phase) == len(q) else np.zeros(len(q), int)
    goal = np.empty_like(ref)
    for p in np.unique(phases):
        ticks = np.nonzero(phases == p)[0]
        goal[ticks] = ref[ticks[-1]]
    return ref, goal


def obstacle_outlines(row: np.ndarray, z_top: float, reach: float = 0.5
                      ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """An obstacle row's outlines: ``(top, wire)``, polylines (k, 2) seen from above and
    (k, 3) in 3D: a sphere's circle and three great circles, a cylinder's circle and its rims
    and sides up to ``z_top``, a box's edges, a plane's square of ``reach`` about its point
    (from above a wall's trace, a floor nothing)."""
    ring = np.linspace(0.0, 2.0 * np.pi, 41)
    c, s = np.cos(ring), np.sin(ring)
    kind = int(row[0])
    if kind == SPHERE:
        x, y, z, r = row[1:5]
        top = [np.column_stack((x + r * c, y + r * s))]
        wire = [np.column_stack((x + r * c, y + r * s, np.full_like(c, z))),
                np.column_stack((x + r * c, np.full_like(c, y), z + r * s)),
                np.column_stack((np.full_like(c, x), y + r * c, z + r * s))]
        return top, wire
    if kind == CYLINDER:
        x, y, r = row[1:4]
        circle = np.column_stack((x + r * c, y + r * s))
        wire = [np.column_stack((circle, np.full_like(c, h))) for h in (0.0, z_top)]
        wire += [np.array([[x + r * a, y + r * b, 0.0], [x + r * a, y + r * b, z_top]])
                 for a, b in ((1, 0), (0, 1), (-1, 0), (0, -1))]
        return [circle], wire
    if kind == BOX:
        centre, half, yaw = row[1:4], row[4:7], row[7]
        R = np.array([[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0],
                      [0.0, 0.0, 1.0]])
        corner = np.array([[sx, sy, sz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)])
        pts = centre + (corner * half) @ R.T
        edges = [(0, 1), (1, 3), (3, 2), (2, 0), (4, 5), (5, 7), (7, 6), (6, 4),
                 (0, 4), (1, 5), (2, 6), (3, 7)]
        return [pts[[0, 1, 3, 2, 0], :2]], [pts[[a, b]] for a, b in edges]
    assert kind == PLANE
    point, n = row[1:4], row[4:7]
    u = np.cross(n, [0.0, 0.0, 1.0] if abs(n[2]) < 0.9 else [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    square = np.array([point + reach * (a * u + b * v)
                       for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))])
    if abs(n[2]) > 0.9:  # a floor or a ceiling: nothing to see from above
        return [], [square]
    along = np.array([-n[1], n[0]]) / np.hypot(n[0], n[1])  # a wall's trace on the floor
    return [np.array([point[:2] - reach * along, point[:2] + reach * along])], [square]


class _ObstacleOutlines:
    """The obstacles' outlines in the view from above (``top``) and in 3D (``view``), carried
    along their velocities to each frame's time (:meth:`at`)."""

    def __init__(self, top, view, rows: np.ndarray, z_top: float) -> None:
        self.rows, self.z_top = rows, z_top
        outlines = [obstacle_outlines(row, z_top) for row in rows]
        self.top = [[top.plot([], [], color="tab:red", lw=1.0, alpha=0.7)[0] for _ in o[0]]
                    for o in outlines]
        self.wire = [[view.plot([], [], [], color="tab:red", lw=1.0, alpha=0.7)[0]
                      for _ in o[1]] for o in outlines]
        #: every line drawn (animated: the obstacles may move)
        self.lines = [line for lines in self.top + self.wire for line in lines]
        self._still = not np.any(rows[:, VELOCITY])
        self._placed = False

    @staticmethod
    def extent(rows: np.ndarray, t_end: float) -> list[np.ndarray]:
        """Points (k, 2) the view from above must show: the outlines at the start and the
        end (a wall's: its trace)."""
        out = [np.zeros((0, 2))]
        for moved in (rows, obstacles_at(rows, t_end)):
            out += [pts for row in moved for pts in obstacle_outlines(row, 1.0)[0]]
        return out

    def at(self, t: float) -> None:
        """Move the outlines to where the obstacles are at ``t`` (s; still ones are placed
        once)."""
        if self._still and self._placed:
            return
        self._placed = True
        for o, row in enumerate(obstacles_at(self.rows, t)):
            flat, wire = obstacle_outlines(row, self.z_top)
            for line, pts in zip(self.top[o], flat, strict=True):
                line.set_data(pts[:, 0], pts[:, 1])
            for line, pts in zip(self.wire[o], wire, strict=True):
                line.set_data_3d(pts[:, 0], pts[:, 1], pts[:, 2])


def _clearance_lines(q: np.ndarray, model: WholeBody, rows: np.ndarray) -> np.ndarray:
    """The closest-point pairs of ``q`` to obstacle ``rows`` as one polyline, (3 k, 3): each
    pair's two points, then NaN to break the line."""
    if not len(rows):
        return np.full((0, 3), np.nan)
    pairs = closest_points(q, model.kinematics, model.collision, rows, CLEARANCE_SHOWN)
    return np.array([row for _j, a, b, _d in pairs
                     for row in (a, b, (np.nan, np.nan, np.nan))]).reshape(-1, 3)


def animate_run(traj: Trajectory, model: WholeBody, path: Path, title: str,
                max_frames: int = MAX_FRAMES) -> Path:
    """Write the animation of one run to ``path`` (.gif); returns the path."""
    a = traj.arrays()
    q = np.asarray(traj.q)
    n = len(q)
    if n < 2:
        raise ValueError(f"{title}: a run of {n} tick(s) has nothing to animate")
    ticks = frame_ticks(n, traj.period, max_frames)
    names = [ARM_BASE_FRAME, *arm_frames(model.config), EFFECTOR_FRAME]
    refs, goals = _references(traj, model, q)
    frames = [frame_poses(model, q[k]) for k in ticks]
    chain = np.array([[dq.translation(f[nm]) for nm in names] for f in frames])
    ee = np.array([dq.translation(model.fkm(qk)) for qk in q[:: max(1, n // 600)]])
    ee_ticks = np.arange(0, n, max(1, n // 600))
    goal_p = np.array([dq.translation(g) for g in goals])
    t = np.arange(n) * traj.period
    u = np.asarray(traj.u_f)

    fig = plt.figure(figsize=(12.0, 4.4), dpi=80)
    top = fig.add_subplot(1, 3, 1)
    view = fig.add_subplot(1, 3, 2, projection="3d")
    err = fig.add_subplot(2, 3, 3)
    cmd = fig.add_subplot(2, 3, 6, sharex=err)
    fig.suptitle(title)

    # --- from above: fixed limits around everything the run visits
    xy = np.concatenate((q[:, :2], ee[:, :2], goal_p[:, :2]))
    for p in traj.planned_base_paths + traj.planned_paths:
        xy = np.concatenate((xy, np.asarray(p)[:, :2]))
    obstacles = np.asarray(traj.obstacles).reshape(-1, ROW)
    xy = np.concatenate((xy, *_ObstacleOutlines.extent(obstacles, (n - 1) * traj.period)))
    lo, hi = xy.min(axis=0) - 0.25, xy.max(axis=0) + 0.25
    side = float(max(hi - lo))
    mid = 0.5 * (lo + hi)
    top.set_xlim(mid[0] - side / 2, mid[0] + side / 2)
    top.set_ylim(mid[1] - side / 2, mid[1] + side / 2)
    top.set_aspect("equal")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.grid(alpha=0.3)
    for p in traj.planned_base_paths:
        top.plot(np.asarray(p)[:, 0], np.asarray(p)[:, 1], ":", color="0.5", lw=1.5)
    for p in traj.planned_paths:
        top.plot(np.asarray(p)[:, 0], np.asarray(p)[:, 1], "-", color="0.6", lw=3, alpha=0.3)
    base_path, = top.plot([], [], "--", color="0.3", lw=1, label="base")
    # Where the controller saw the base, when that was not the truth (tracker, odometry).
    seen = np.asarray(traj.q_seen).reshape(-1, 3)  # (0, 3) when it saw the truth
    seen_path, = top.plot([], [], "-", color="tab:purple", lw=1, alpha=0.8,
                          label="base as the controller saw it" if len(seen) else None)
    ee_path, = top.plot([], [], "-", color="tab:blue", lw=1.2, label="end effector")
    base_disc = plt.Circle((0, 0), 0.17, color="0.35", alpha=0.5)
    top.add_patch(base_disc)
    heading, = top.plot([], [], "-", color="k", lw=1.5)
    arm_top, = top.plot([], [], "-o", color="tab:orange", lw=2.5, ms=3)
    goal_top, = top.plot([], [], "*", color="tab:green", ms=14, label="goal")
    clear_top, = top.plot([], [], "-", color="m", lw=1,
                          label="closest points" if len(obstacles) else None)
    top.legend(fontsize=7, loc="upper left")

    # --- 3D
    z_hi = max(0.6, float(chain[:, :, 2].max()) + 0.1, float(goal_p[:, 2].max()) + 0.1)
    view.set_xlim(mid[0] - side / 2, mid[0] + side / 2)
    view.set_ylim(mid[1] - side / 2, mid[1] + side / 2)
    view.set_zlim(0.0, z_hi)
    view.set_box_aspect((1.0, 1.0, max(0.35, z_hi / side)), zoom=1.25)
    view.set_xlabel("x")
    view.set_ylabel("y")
    view.set_zlabel("z")
    view.view_init(elev=25, azim=-60)
    arm3d, = view.plot([], [], [], "-o", color="tab:orange", lw=3, ms=3)
    base3d, = view.plot([], [], [], "-", color="0.35", lw=2)
    ee3d, = view.plot([], [], [], "-", color="tab:blue", lw=1)
    axes3d = {who: [view.plot([], [], [], "-", color=c, lw=2)[0] for c in ("r", "g", "b")]
              for who in ("ee", "reference")}
    goal3d, = view.plot([], [], [], "*", color="tab:green", ms=12)
    drawn_obstacles = _ObstacleOutlines(top, view, obstacles, z_hi)
    # The closest points between robot and obstacles within CLEARANCE_SHOWN (issue 23 item 5),
    # as the controller's clearance_markers show them: one line per pair.
    clear3d, = view.plot([], [], [], "-", color="m", lw=1)

    # --- error and commands
    err.semilogy(t, a["goal_error"], color="tab:blue", lw=1)
    err.axhline(0.04, color="k", lw=0.6, ls=":")
    err.set_ylabel("‖vec8(1 − x̃)‖")
    err.grid(alpha=0.3)
    cmd.plot(t, u[:, 0], lw=1, label="ω_r")
    cmd.plot(t, u[:, 1], lw=1, label="ω_l")
    cmd.plot(t, np.abs(u[:, 2:]).max(axis=1), lw=1, label="max |θ̇ᵢ|")
    cmd.set_ylabel("rad/s")
    cmd.set_xlabel("time [s]")
    cmd.grid(alpha=0.3)
    cmd.legend(fontsize=7, loc="upper right")
    cursors = [ax.axvline(0.0, color="r", lw=0.8) for ax in (err, cmd)]
    clock = top.text(0.98, 0.02, "", transform=top.transAxes, ha="right", fontsize=9)
    ring = np.linspace(0, 2 * np.pi, 40)
    fig.tight_layout()

    def axes_of(x: np.ndarray, lines) -> None:
        p = dq.translation(x)
        R = dq.rotation_matrix(x)
        for i, line in enumerate(lines):
            tip = p + _AXIS_LENGTH * R[:, i]
            line.set_data_3d([p[0], tip[0]], [p[1], tip[1]], [p[2], tip[2]])

    def draw(i: int):
        k = int(ticks[i])
        c = chain[i]
        qk = q[k]
        base_path.set_data(q[: k + 1, 0], q[: k + 1, 1])
        seen_path.set_data(seen[: k + 1, 0], seen[: k + 1, 1])
        shown = ee_ticks <= k
        ee_path.set_data(ee[shown, 0], ee[shown, 1])
        base_disc.center = (qk[0], qk[1])
        heading.set_data([qk[0], qk[0] + 0.17 * math.cos(qk[2])],
                         [qk[1], qk[1] + 0.17 * math.sin(qk[2])])
        arm_top.set_data(c[:, 0], c[:, 1])
        goal_top.set_data([goal_p[k, 0]], [goal_p[k, 1]])
        arm3d.set_data_3d(c[:, 0], c[:, 1], c[:, 2])
        base3d.set_data_3d(qk[0] + 0.17 * np.cos(ring), qk[1] + 0.17 * np.sin(ring),
                           np.full_like(ring, 0.08))
        ee3d.set_data_3d(ee[shown, 0], ee[shown, 1], ee[shown, 2])
        axes_of(frames[i][EFFECTOR_FRAME], axes3d["ee"])
        axes_of(refs[k], axes3d["reference"])
        goal3d.set_data_3d([goal_p[k, 0]], [goal_p[k, 1]], [goal_p[k, 2]])
        drawn_obstacles.at(t[k])
        lines = _clearance_lines(qk, model, obstacles_at(obstacles, t[k]))
        clear3d.set_data_3d(lines[:, 0], lines[:, 1], lines[:, 2])
        clear_top.set_data(lines[:, 0], lines[:, 1])
        for cur in cursors:
            cur.set_xdata([t[k], t[k]])
        clock.set_text(f"t = {t[k]:.2f} s")
        return []

    # Blitting: the axes, ticks and full curves are drawn once; each frame restores them and
    # draws only the moving artists (a full redraw per frame took 0.2 s, mostly tick labels).
    moving = [base_path, seen_path, ee_path, base_disc, heading, arm_top, goal_top, arm3d,
              base3d, ee3d, goal3d, *axes3d["ee"], *axes3d["reference"], *cursors, clock,
              clear3d, clear_top, *drawn_obstacles.lines]
    for artist in moving:
        artist.set_animated(True)
    canvas = fig.canvas
    assert isinstance(canvas, FigureCanvasAgg)  # matplotlib.use("Agg") above
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    images: list[Image.Image] = []
    palette: Image.Image | None = None
    for i in range(len(ticks)):
        draw(i)
        canvas.restore_region(background)
        for artist in moving:
            artist.axes.draw_artist(artist)
        frame = Image.fromarray(np.asarray(canvas.buffer_rgba())[:, :, :3].copy())
        # One palette for every frame (the last frame's: it has every path drawn), no
        # dithering: the unchanged parts stay identical from frame to frame, and GIF's LZW
        # compresses them well (a palette per frame doubled the file).
        images.append(frame)
    palette = images[-1].quantize(colors=96, method=Image.Quantize.MEDIANCUT)
    images = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    plt.close(fig)
    path.parent.mkdir(parents=True, exist_ok=True)
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / FPS),
                   loop=0, optimize=True)
    return path
