"""Pictures from results: the paper's Figs. 3-12, the estimate (Fig. 13) and an animation. No simulation in here.

Every function takes a :class:`~mecanum.paths.trajectory.Trajectory` and/or a
:class:`~mecanum.sim.loop.Result` and a path to write (PNG, or GIF for the animation);
axes are labelled in mm, degrees and seconds.
"""

from __future__ import annotations

import math

import numpy as np

from mecanum.analysis.canvas import new_figure, save_figure

__all__ = ["save_path_figure", "save_velocity_figure", "save_run_figures", "save_tracking_figures",
           "save_estimate_figure", "save_animation", "turning_reversals", "draw_footprints", "holonomic"]

WHEELS = ("w_fl", "w_fr", "w_rl", "w_rr")
WHEEL_LABELS = ("front left", "front right", "rear left", "rear right")


def _save(fig, path) -> None:
    save_figure(fig, path, bbox_inches="tight")


def turning_reversals(traj) -> np.ndarray:
    """Sample indices where the path's turning direction reverses (signed curvature changes sign).

    Uses the curve's exact curvature at the samples' parameters when the trajectory keeps
    its curve, else the sign of Omega_d.
    """
    if traj.curve is not None:
        k = np.asarray(traj.curve.curvature(traj.u), dtype=float)
    else:
        k = np.asarray(traj.omega, dtype=float)
    k = np.nan_to_num(k)
    s = np.sign(np.where(np.abs(k) > 1e-9 * max(np.abs(k).max(), 1e-300), k, 0.0))
    nz = np.flatnonzero(s != 0)
    flips = nz[1:][s[nz[1:]] != s[nz[:-1]]]
    return flips


def holonomic(traj) -> bool:
    """Whether the trajectory's heading is its own (not the path tangent): then figures draw it."""
    return getattr(traj, "heading", None) is not None or bool(np.any(np.asarray(traj.vy) != 0.0))


def draw_footprints(ax, x, y, phi, color, count: int = 14, size=(0.32, 0.27), label=None, style="-") -> None:
    """The robot's footprint (a ``size`` = length, width rectangle in m, scaled down on small paths) with a
    line to its front, at ``count`` poses evenly spread over the samples ``x``, ``y``, ``phi``."""
    n = len(x)
    if n == 0:
        return
    idx = np.unique(np.linspace(0, n - 1, min(count, n)).round().astype(int))
    extent = max(float(np.ptp(x)), float(np.ptp(y)), 1e-9)
    k = min(1.0, extent / (6.0 * size[0]))
    hl, hw = 0.5 * size[0] * k, 0.5 * size[1] * k
    box = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw], [hl, hw], [hl, 0.0], [0.0, 0.0]])  # + centre-front
    for j, i in enumerate(idx):
        c, s_ = math.cos(phi[i]), math.sin(phi[i])
        px = x[i] + c * box[:, 0] - s_ * box[:, 1]
        py = y[i] + s_ * box[:, 0] + c * box[:, 1]
        ax.plot(px, py, style, color=color, lw=0.9, alpha=0.8, label=label if j == 0 else None)


def save_path_figure(traj, path) -> None:
    """Fig. 3: the desired path with its control points (when it is a Bezier curve) and reversals."""
    fig, ax = new_figure(figsize=(7, 6))
    ax.plot(traj.x, traj.y, "-", color="tab:orange", lw=2, label="desired path")
    cp = getattr(traj.curve, "control_points", None)
    lo = np.array([traj.x.min(), traj.y.min()])
    hi = np.array([traj.x.max(), traj.y.max()])
    margin = 0.35 * max(hi - lo) + 0.1
    if cp is not None:
        # show every control point that lies within one path-size of the path's box
        near = np.all((cp >= lo - max(hi - lo)) & (cp <= hi + max(hi - lo)), axis=1)
        if near.any():
            lo, hi = np.minimum(lo, cp[near].min(axis=0)), np.maximum(hi, cp[near].max(axis=0))
            margin = 0.05 * max(hi - lo) + 0.1
        inside = np.all((cp >= lo - margin) & (cp <= hi + margin), axis=1)
        label = "control points" + ("" if inside.all() else f" ({int((~inside).sum())} outside this view)")
        ax.plot(cp[:, 0], cp[:, 1], "o--", color="0.5", ms=5, lw=0.8, label=label)
        for i, (x, y) in enumerate(cp, start=1):
            if inside[i - 1]:
                ax.annotate(f"A{i}", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
    if holonomic(traj):
        draw_footprints(ax, traj.x, traj.y, traj.phi, "tab:purple", label="desired heading (robot footprint)")
    rev = turning_reversals(traj)
    ax.plot(traj.x[rev], traj.y[rev], "kx", ms=8, label="turning reversals")
    for j, i in enumerate(rev, start=1):
        ax.annotate(str(j), (traj.x[i], traj.y[i]), textcoords="offset points", xytext=(-10, -12), fontsize=8)
    ax.set_xlim(lo[0] - margin, hi[0] + margin)
    ax.set_ylim(lo[1] - margin, hi[1] + margin)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"Desired path ({traj.steps} steps, {traj.profile} profile)")
    _save(fig, path)


def save_velocity_figure(traj, path) -> None:
    """Fig. 4: V_d and Omega_d against time."""
    fig, (a1, a2) = new_figure(2, 1, figsize=(8, 5), sharex=True)
    a1.plot(traj.t, traj.v, color="tab:blue", label="V_d (speed along the path)")
    a1.set_ylabel("V_d (m/s)")
    if holonomic(traj):  # the body twist in the desired robot frame
        a1.plot(traj.t, traj.vx, "--", color="tab:green", lw=1, label="vx_d (forward)")
        a1.plot(traj.t, traj.vy, "--", color="tab:purple", lw=1, label="vy_d (sideways)")
        a1.set_ylabel("velocity (m/s)")
        a1.legend(fontsize=7)
    a2.plot(traj.t, traj.omega, color="tab:red")
    a2.set_ylabel("Omega_d (rad/s)")
    a2.set_xlabel("t (s)")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    a1.set_title("Desired linear and angular velocity")
    _save(fig, path)


def _errors(res, traj, path) -> None:
    fig, axs = new_figure(3, 1, figsize=(9, 7), sharex=True)
    t = res["t"]
    rev = turning_reversals(traj)
    rev = rev[rev < len(t)]
    for ax, col, scale, label in ((axs[0], "ex", 1e3, "e_x (mm)"), (axs[1], "ey", 1e3, "e_y (mm)"),
                                  (axs[2], "ephi", 180 / math.pi, "e_phi (deg)")):
        y = res[col] * scale
        ax.plot(t, y, lw=1)
        ax.plot(t[rev], y[rev], "kx", ms=6)
        for j, i in enumerate(rev, start=1):
            ax.annotate(str(j), (t[i], y[i]), textcoords="offset points", xytext=(2, 4), fontsize=7)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axs[0].set_title("Tracking errors (world frame); x: turning reversals 1..%d" % len(rev))
    axs[2].set_xlabel("t (s)")
    _save(fig, path)


def _params(res, prefix_w, prefix_b, title, path) -> None:
    fig, (a1, a2) = new_figure(2, 1, figsize=(9, 6), sharex=True)
    t = res["t"]
    for c in [c for c in res.columns if c.startswith(prefix_b)]:
        a1.plot(t, res[c], lw=1, label=c)
    for c in [c for c in res.columns if c.startswith(prefix_w)]:
        a2.plot(t, res[c], lw=1, label=c)
    a1.set_ylabel("bias")
    a2.set_ylabel("weight")
    a2.set_xlabel("t (s)")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(fontsize=6, ncol=5, loc="best")
    a1.set_title(title)
    _save(fig, path)


def _actual_path(res, traj, path) -> None:
    fig, ax = new_figure(figsize=(7, 6))
    ax.plot(traj.x, traj.y, color="tab:orange", lw=2, label="desired")
    ax.plot(res["x"], res["y"], color="tab:blue", lw=1, label="robot")
    if holonomic(traj):  # the heading, desired and actual, at the same instants
        draw_footprints(ax, res["x_d"], res["y_d"], res["phi_d"], "tab:orange", count=10, label="desired pose")
        draw_footprints(ax, res["x"], res["y"], res["phi"], "tab:blue", count=10, label="robot pose", style=":")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title("Desired and actual path")
    _save(fig, path)


def save_estimate_figure(res, traj, path) -> None:
    """Fig. 13 (a run whose sensor is not ``truth``): desired path, true path and what the controller saw;
    below, the estimate's position (mm) and heading (deg) error against time."""
    fig, (a1, a2) = new_figure(2, 1, figsize=(8, 9), gridspec_kw={"height_ratios": (2.2, 1)})
    a1.plot(traj.x, traj.y, color="tab:orange", lw=2, label="desired")
    a1.plot(res["x"], res["y"], color="tab:blue", lw=1, label="true (plant)")
    a1.plot(res["x_meas"], res["y_meas"], "--", color="tab:red", lw=1, label="estimate (what the controller saw)")
    a1.set_aspect("equal")
    a1.set_xlabel("x (m)")
    a1.set_ylabel("y (m)")
    a1.grid(alpha=0.3)
    a1.legend(fontsize=8)
    a1.set_title(f"Truth, estimate and desired path (sensor: {res.info.get('sensor', '?')})")
    t = res["t"]
    d = res["phi_meas"] - res["phi"]
    a2.plot(t, 1e3 * np.hypot(res["x_meas"] - res["x"], res["y_meas"] - res["y"]), color="tab:red", lw=1,
            label="position error (mm)")
    a2.set_ylabel("|estimate - truth| (mm)")
    a2.set_xlabel("t (s)")
    a2.grid(alpha=0.3)
    b = a2.twinx()
    b.plot(t, np.degrees(np.arctan2(np.sin(d), np.cos(d))), color="0.4", lw=0.8, label="heading error (deg)")
    b.set_ylabel("heading error (deg)")
    a2.legend(handles=a2.get_lines() + b.get_lines(), fontsize=7, loc="upper left")
    _save(fig, path)


def _cost(res, path) -> None:
    fig, ax = new_figure(figsize=(9, 3.5))
    ax.semilogy(res["t"], np.maximum(res["cost"], 1e-30), lw=1)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("E = 1/2 |u_r - u_n|^2")
    ax.grid(alpha=0.3)
    ax.set_title("Training cost")
    _save(fig, path)


def _body_velocities(res, path) -> None:
    fig, axs = new_figure(3, 1, figsize=(9, 7), sharex=True)
    t = res["t"]
    vx_col, vy_col = ("vx_d", "vy_d") if "vx_d" in res else ("v_d", None)  # logs from before vx_d, vy_d
    for ax, cmd, label, refcol in ((axs[0], "vx_cmd", "V_x (m/s)", vx_col), (axs[1], "vy_cmd", "V_y (m/s)", vy_col),
                                   (axs[2], "omega_cmd", "Omega (rad/s)", "omega_d")):
        ax.plot(t, res[cmd], lw=1, label="command sent")
        if "ur1" in res:
            i = {"vx_cmd": 1, "vy_cmd": 2, "omega_cmd": 3}[cmd]
            base = res[refcol] if refcol else 0.0 * t
            ax.plot(t, base - res[f"ur{i}"], "--", lw=1, label="reference controller")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axs[0].set_title("Body velocities: network command against the reference controller")
    axs[2].set_xlabel("t (s)")
    _save(fig, path)


def _per_wheel(t, columns, ylabel, title, path) -> None:
    """One line per wheel against time: ``columns`` are the four wheels' series (front left first)."""
    fig, ax = new_figure(figsize=(9, 4))
    for y, lab in zip(columns, WHEEL_LABELS):
        ax.plot(t, y, lw=1, label=lab)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=4)
    ax.set_title(title)
    _save(fig, path)


def save_tracking_figures(res, traj, out) -> list[str]:
    """The desired and actual path (Fig. 5) and the tracking errors (Fig. 6) of a log with poses and
    errors only (an evaluated recording); returns the file names written into folder ``out``."""
    from pathlib import Path

    _actual_path(res, traj, Path(out) / "fig05_paths.png")
    _errors(res, traj, Path(out) / "fig06_errors.png")
    return ["fig05_paths.png", "fig06_errors.png"]


def run_figure_jobs(res, traj, out, robot=None) -> list[tuple[str, object]]:
    """The paper's Figs. 3-12 for a run (and Fig. 13, the estimate, when its sensor is not ``truth``) as
    (file name, zero-argument drawing function) pairs, in file order.

    Nothing is drawn yet: :func:`save_run_figures` calls them in turn, and
    :mod:`mecanum.analysis.drawing` spreads them over processes.
    """
    from functools import partial
    from pathlib import Path

    out = Path(out)
    jobs = [("fig03_path_design.png", partial(save_path_figure, traj)),
            ("fig04_desired_velocity.png", partial(save_velocity_figure, traj)),
            ("fig05_paths.png", partial(_actual_path, res, traj)),
            ("fig06_errors.png", partial(_errors, res, traj))]
    if "cost" in res:
        jobs.append(("fig07_cost.png", partial(_cost, res)))
    if "W1_00" in res:
        jobs.append(("fig08_layer1.png", partial(_params, res, "W1_", "b1_", "First layer: b1 and W1")))
        jobs.append(("fig09_layer2.png", partial(_params, res, "W2_", "b2_", "Second layer: b2 and W2")))
    jobs.append(("fig10_body_velocities.png", partial(_body_velocities, res)))
    jobs.append(("fig11_wheel_speeds.png", partial(_per_wheel, res["t"], [res[c] for c in WHEELS],
                                                   "wheel speed (rad/s)", "Commanded wheel speeds")))
    if "ur1" in res and "un1" in res:
        jobs.append(("fig12_wheel_speed_errors.png", partial(_wheel_speed_errors, res, robot)))
    if res.info.get("sensor", "truth") != "truth":
        jobs.append(("fig13_estimate.png", partial(save_estimate_figure, res, traj)))
    return [(name, partial(fn, path=out / name)) for name, fn in jobs]


def _wheel_speed_errors(res, robot, path) -> None:
    from mecanum.analysis.metrics import command_deviation

    _, du = command_deviation(res, robot)
    _per_wheel(res["t"], du.T, "network - reference (rad/s)",
               "Wheel-speed error: network command minus reference command", path)


def save_run_figures(res, traj, out, robot=None) -> list[str]:
    """Write the paper's Figs. 3-12 (and 13, see :func:`run_figure_jobs`) for a run into folder ``out``; returns
    the file names."""
    jobs = run_figure_jobs(res, traj, out, robot)
    for _, draw in jobs:
        draw()
    return [name for name, _ in jobs]


def save_animation(res, traj, path, robot=None, frames: int = 100, fps: int = 12, length: float = 0.38,
                   width: float = 0.26) -> None:
    """An animated GIF of the robot's footprint and four wheels following the path.

    ``frames`` evenly spaced steps are drawn at ``fps`` frames per second; the body is
    ``length`` x ``width`` metres (the paper's 380 x 260 mm) and the wheels come from
    ``robot``. The static background is drawn once and each frame only redraws the robot
    (blitting); Pillow (matplotlib's own dependency) writes each frame's time stamp, in matplotlib's
    font, onto it (a third of a frame's cost when matplotlib laid out a new text every frame), and
    the GIF atomically; the frames share one palette.
    """
    from matplotlib.patches import Polygon
    from matplotlib.font_manager import FontProperties, findfont
    from PIL import Image, ImageDraw, ImageFont

    from mecanum.io.files import atomic_writer
    from mecanum.model.robot import Robot

    robot = robot or Robot()
    fig, ax = new_figure(figsize=(5, 4.6), dpi=80)
    ax.plot(traj.x, traj.y, color="tab:orange", lw=1.5, label="desired")
    pad = 0.4
    ax.set_xlim(min(traj.x.min(), res["x"].min()) - pad, max(traj.x.max(), res["x"].max()) + pad)
    ax.set_ylim(min(traj.y.min(), res["y"].min()) - pad, max(traj.y.max(), res["y"].max()) + pad)
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    trail, = ax.plot([], [], color="tab:blue", lw=1, label="robot", animated=True)
    ax.legend(loc="upper right", fontsize=7)
    body = Polygon(np.zeros((4, 2)), closed=True, fc="tab:blue", alpha=0.5, ec="k", animated=True)
    wheels = [Polygon(np.zeros((4, 2)), closed=True, fc="k", animated=True) for _ in range(4)]
    for p in (body, *wheels):
        ax.add_patch(p)
    wl, wr, rw = robot.wheelbase / 2, robot.track / 2, robot.wheel_radius
    idx = np.linspace(0, len(res) - 1, max(1, min(frames, len(res)))).astype(int)

    def rect(cx, cy, phi, hl, hw):
        c, s = math.cos(phi), math.sin(phi)
        pts = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
        return pts @ np.array([[c, s], [-s, c]]) + [cx, cy]

    fig.canvas.draw()
    background = fig.canvas.copy_from_bbox(fig.bbox)
    font = ImageFont.truetype(findfont(FontProperties()), 8 * fig.dpi / 72)  # 8 pt, as the axes' text
    sx, sy = ax.transAxes.transform((0.02, 0.96))  # the stamp's top left corner (pixels from the bottom)
    corner = (round(sx), round(fig.bbox.height - sy))
    images = []
    xs, ys, ph, ts = res["x"], res["y"], res["phi"], res["t"]
    for k in idx:
        fig.canvas.restore_region(background)
        x, y, phi = xs[k], ys[k], ph[k]
        c, s = math.cos(phi), math.sin(phi)
        body.set_xy(rect(x, y, phi, length / 2, width / 2))
        for w, (px, py) in zip(wheels, ((wl, wr), (wl, -wr), (-wl, wr), (-wl, -wr))):
            w.set_xy(rect(x + c * px - s * py, y + s * px + c * py, phi, rw, 0.02))
        trail.set_data(xs[: k + 1], ys[: k + 1])
        for a in (trail, body, *wheels):
            ax.draw_artist(a)
        fig.canvas.blit(fig.bbox)
        frame = Image.fromarray(np.asarray(fig.canvas.buffer_rgba()), "RGBA").convert("RGB")  # (a copy)
        ImageDraw.Draw(frame).text(corner, f"t = {ts[k]:.1f} s", fill=(0, 0, 0), font=font, anchor="la")
        images.append(frame)
    # one 64-colour palette for every frame, from the first and last frames side by side (all the
    # colours the animation uses); frames map to it without dithering (docs/decisions.md#gif-palette)
    ends = np.concatenate([np.asarray(images[0]), np.asarray(images[-1])], axis=1)
    palette = Image.fromarray(ends).quantize(colors=64)
    images = [a.quantize(palette=palette, dither=0) for a in images]  # 0: Dither.NONE
    with atomic_writer(path, "wb") as fh:
        images[0].save(fh, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
