"""The time-optimal timing of a fixed path within wheel-speed and wheel-acceleration limits.

For a geometric path with its heading profile, parametrised by arc length s, the desired body
twist in the desired robot frame is s_dot g(s), with g(s) = (cos(theta - phi), sin(theta - phi),
dphi/ds) (theta the tangent's direction, phi the desired heading). The wheel speeds are then
w = J g(s) s_dot (linear in s_dot) and the wheel accelerations J (g'(s) s_dot^2 + g(s) s_ddot).
On the phase plane x = s_dot^2 (dx/ds = 2 s_ddot) every limit is linear in (x, s_ddot):

* |J_i g| sqrt(x) <= max_wheel_speed, sqrt(x) <= max_speed (or a zone's max_speed): an upper
  bound on x, the maximum velocity curve (MVC);
* |J_i g' x + J_i g s_ddot| <= max_wheel_accel, |s_ddot| <= max_accel (or a zone's): an interval
  of admissible s_ddot for each x, non-empty up to an acceleration MVC (found by bisection).

:func:`time_optimal` runs the standard forward-backward pass (TOPP by numerical integration):
backward from the end at the largest deceleration, clipped to the MVC, then forward from the start
at the largest acceleration, clipped to the backward curve. s_ddot is constant on each grid cell,
so s(t) is piecewise quadratic and the sampling at dt is exact to the pass (docs/decisions.md
#time-optimal-profile: the grid and the error it leaves). Each step holds the mean twist over the step
(:meth:`Profile.held`, #time-optimal-held-twist); with dt the pass also bounds the change of the held wheel
speeds between two steps where the curvature or the heading rate jumps (:func:`step_limit`,
#time-optimal-jumps), and it plans with the wheel limits x (1 - ``Limits.margin``) (#limit-margin).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mecanum.errors import ConfigError

__all__ = ["Limits", "Profile", "time_optimal", "sample", "direction_on_grid", "GRID_STEP", "GRID_MIN", "SUB"]

#: Arc-length grid: cells of GRID_STEP metres, at least GRID_MIN and at most GRID_MAX of them.
GRID_STEP = 1e-3
GRID_MIN = 2000
GRID_MAX = 8000
#: Sub-samples per cell where the speed limits are checked (the MVC at a node is the smallest limit
#: over its two neighbouring cells, so the speed between nodes stays within the limit too).
SUB = 4
#: The slowest path speed a limit may force (m/s) before the request is refused as infeasible.
MIN_SPEED = 1e-3


@dataclass(frozen=True)
class Limits:
    """What the ``time_optimal`` profile must respect beyond max_speed and max_accel.

    ``robot``: a :class:`~mecanum.model.robot.Robot` (its Jacobian, ``max_wheel_speed`` and
    ``max_wheel_accel``; None: no wheel limits); ``heading``: a heading mode (None: the tangent);
    ``zones``: ``[{"from": f0, "to": f1, "max_speed": v, "max_accel": a}, ...]`` (fractions of the
    arc length; either limit may be missing); ``start_speed``, ``end_speed`` (m/s).
    """

    robot: object = None
    heading: object = None
    zones: tuple = ()
    start_speed: float = 0.0
    end_speed: float = 0.0
    #: The fraction of the wheel limits the plan leaves to the controller: it plans with
    #: max_wheel_speed (1 - margin) and max_wheel_accel (1 - margin) (``trajectory.limit_margin``).
    margin: float = 0.0


@dataclass
class Profile:
    """The pass's result on its grid: arc length ``s`` (m), path speed ``sd`` (m/s), node times ``T`` (s),
    the speed limits ``mvc`` (m/s, the tightest of the MVCs), the binding constraint of each cell
    ``binding`` (``"speed"``, ``"wheel_speed"``, ``"accel"``, ``"wheel_accel"``), and the body-twist
    direction ``g`` (n, 3) with its s-derivative ``dg``; ``G`` (m, 3) is the integral of g over the fine grid
    ``s_fine`` (its last column the heading itself), from which :meth:`held` takes each step's mean twist."""

    s: np.ndarray
    sd: np.ndarray
    T: np.ndarray
    mvc: np.ndarray
    binding: list
    g: np.ndarray = field(repr=False)
    dg: np.ndarray = field(repr=False)
    accel: np.ndarray = field(repr=False)  # s_ddot on each cell (n-1,)
    s_fine: np.ndarray = field(default=None, repr=False)
    G: np.ndarray = field(default=None, repr=False)
    margin: float = 0.0  # the share of the wheel limits left to the controller (Limits.margin)

    @property
    def duration(self) -> float:
        return float(self.T[-1])

    def at(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Arc length s(t) (m) and path speed s_dot(t) (m/s) at times t (clipped to [0, duration])."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        j = np.clip(np.searchsorted(self.T, t, side="right") - 1, 0, len(self.s) - 2)
        tau = t - self.T[j]
        a = self.accel[j]
        s = self.s[j] + self.sd[j] * tau + 0.5 * a * tau * tau
        v = np.maximum(self.sd[j] + a * tau, 0.0)
        return np.minimum(s, self.s[-1]), v

    def held(self, t, dt: float, end_speed: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """The path speed (m/s) and body twist (n, 3) that step k holds over [t_k, t_k + dt]: their means over
        the step, (s(t_k + dt) - s(t_k)) / dt and (G(s(t_k + dt)) - G(s(t_k))) / dt (docs/decisions.md
        #time-optimal-held-twist); after the last sample ``end_speed`` and g there times it."""
        s0, _ = self.at(t)
        s1, _ = self.at(np.asarray(t, dtype=float) + dt)
        twist = np.column_stack([np.interp(s1, self.s_fine, self.G[:, i]) - np.interp(s0, self.s_fine, self.G[:, i])
                                 for i in range(3)]) / dt
        v = (s1 - s0) / dt
        v[-1], twist[-1] = end_speed, self.g[-1] * end_speed
        return v, twist


def integral(s_fine: np.ndarray, g_fine: np.ndarray, phi_fine: np.ndarray) -> np.ndarray:
    """G(s), the integral of g from 0 (trapezoid rule on the fine grid), its heading column the unwrapped
    heading itself (exact at the grid points, so the held Omega_d meets the sampled heading)."""
    G = np.zeros_like(g_fine)
    G[1:] = np.cumsum(0.5 * (g_fine[1:] + g_fine[:-1]) * np.diff(s_fine)[:, None], axis=0)
    G[:, 2] = np.unwrap(phi_fine) - phi_fine[0]
    return G


def _direction(curve, heading, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """g at curve parameters u: the body twist per unit path speed, (n, 3), and the heading there (n,)."""
    d1 = np.atleast_2d(curve.derivative(u, 1))
    speed = np.hypot(d1[:, 0], d1[:, 1])
    theta = np.arctan2(d1[:, 1], d1[:, 0])
    if heading is None:
        d2 = np.atleast_2d(curve.derivative(u, 2))
        rate = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed**2
        phi = theta
    else:
        phi, rate, _ = heading.derivatives(curve, u)
    rel = theta - np.asarray(phi, dtype=float)
    return np.column_stack([np.cos(rel), np.sin(rel), np.asarray(rate, dtype=float) / speed]), np.asarray(phi, float)


def direction_on_grid(curve, heading, points: int) -> tuple[np.ndarray, np.ndarray]:
    """Arc lengths of ``points`` evenly spaced grid points and g there, (points,), (points, 3)."""
    s, u = _grid(curve, float(curve.length()), points - 1)
    return s, _direction(curve, heading, u)[0]


def _zone_limits(s: np.ndarray, total: float, zones, max_speed: float, max_accel: float):
    """The speed and acceleration limits (m/s, m/s^2) at arc lengths s, zones applied."""
    vmax = np.full(len(s), float(max_speed))
    amax = np.full(len(s), float(max_accel))
    for z in zones:
        inside = (s >= z["from"] * total - 1e-12) & (s <= z["to"] * total + 1e-12)
        if z.get("max_speed") is not None:
            vmax[inside] = np.minimum(vmax[inside], z["max_speed"])
        if z.get("max_accel") is not None:
            amax[inside] = np.minimum(amax[inside], z["max_accel"])
    return vmax, amax


def _slope(s_fine: np.ndarray, g_fine: np.ndarray, s: np.ndarray, width: float) -> np.ndarray:
    """dg/ds at the nodes s as the difference of g over ``width`` metres (the path the robot covers in one
    control period at max_speed): g' itself where g is smooth, and a finite slope at a jump of the
    curvature or the heading rate (where the continuous-time optimum would have to stop)."""
    total = float(s_fine[-1])
    width = min(width, total)
    a = np.clip(s - 0.5 * width, 0.0, total - width)
    b = a + width
    ga = np.column_stack([np.interp(a, s_fine, g_fine[:, i]) for i in range(3)])
    gb = np.column_stack([np.interp(b, s_fine, g_fine[:, i]) for i in range(3)])
    return (gb - ga) / width


def held_change(s_fine: np.ndarray, G: np.ndarray, s: np.ndarray, width: float) -> np.ndarray:
    """At each s (n,), the mean of g over [s, s + width] minus its mean over [s - width, s], (n, 3): per unit path
    speed, how much the held twist changes between two steps of ``width`` metres whose boundary lies at s
    (beyond the ends g is continued as it is there)."""
    total = float(s_fine[-1])

    def at(q):
        inner = np.clip(q, 0.0, total)
        g_end = np.where((q > total)[:, None], G[-1] - G[-2], G[1] - G[0]) / (s_fine[1] - s_fine[0])
        return np.column_stack([np.interp(inner, s_fine, G[:, i]) for i in range(3)]) + (q - inner)[:, None] * g_end

    return (at(s + width) - 2.0 * at(s) + at(s - width)) / width


def step_limit(jump: np.ndarray, most: float) -> np.ndarray:
    """The x = s_dot^2 limit at which every wheel's held speed changes by at most ``most`` (rad/s) from one
    control step to the next: ``jump`` (n, 4) is each wheel's :func:`held_change`, so the change is |jump| s_dot.
    Where g is smooth this is the acceleration limit again (slightly tighter below max_speed); at a jump of the
    curvature or the heading rate it bounds the whole step of the wheel speeds wherever the jump falls within
    the control steps (docs/decisions.md#time-optimal-jumps)."""
    top = np.max(np.abs(jump), axis=1)
    return np.where(top > 1e-12, (most / np.maximum(top, 1e-12)) ** 2, np.inf)


def _window_min(values: np.ndarray, sub: int) -> np.ndarray:
    """At each node (every ``sub``-th value), the smallest value over its two neighbouring cells."""
    n = (len(values) - 1) // sub
    cells = values[: n * sub + 1]
    per_cell = np.minimum(cells[:-1].reshape(n, sub).min(axis=1), cells[sub::sub])
    node = np.empty(n + 1)
    node[0], node[-1] = per_cell[0], per_cell[-1]
    node[1:-1] = np.minimum(per_cell[:-1], per_cell[1:])
    return node


def _bounds(b, c, x, A, amax):
    """The admissible s_ddot interval (lo, hi) at phase-plane points x, arrays (n,), from the wheel rows
    b = J g, c = J g' (n, 4), the wheel-acceleration limit A (None: none) and the path's amax (n,)."""
    lo, hi = -amax.copy(), amax.copy()
    if A is not None:
        for i in range(b.shape[1]):
            bi, ci = b[:, i], c[:, i] * x
            nz = np.abs(bi) > 1e-12
            safe = np.where(nz, bi, 1.0)
            u1, u2 = (-A - ci) / safe, (A - ci) / safe
            lo = np.where(nz, np.maximum(lo, np.minimum(u1, u2)), lo)
            hi = np.where(nz, np.minimum(hi, np.maximum(u1, u2)), hi)
            # b_i = 0: the wheel's acceleration is c_i x alone, a bound on x (handled by the accel MVC)
            lo = np.where(~nz & (np.abs(ci) > A), np.inf, lo)
    return lo, hi


def _accel_mvc(b, c, A, amax, x_top: np.ndarray) -> np.ndarray:
    """The largest x <= x_top at each node where some s_ddot meets every acceleration limit."""
    lo, hi = _bounds(b, c, x_top, A, amax)
    ok = lo <= hi
    if ok.all():
        return x_top
    low, high = np.zeros_like(x_top), x_top.copy()
    bad = ~ok
    for _ in range(60):
        mid = 0.5 * (low + high)
        l2, h2 = _bounds(b[bad], c[bad], mid[bad], A, amax[bad])
        good = l2 <= h2
        low[bad] = np.where(good, mid[bad], low[bad])
        high[bad] = np.where(good, high[bad], mid[bad])
    out = x_top.copy()
    out[bad] = low[bad]
    return out


def _where(curve, s_j: float, total: float, u: float) -> str:
    p = np.atleast_2d(curve.point(u))[0]
    return f"at {100 * s_j / total:.1f} % of the path (u = {u:.4f}, near ({p[0]:.3f}, {p[1]:.3f}) m)"


def _grid(curve, total: float, points: int | None = None):
    """Arc lengths of the fine grid (SUB sub-samples per cell) and their curve parameters: the arc length
    of a uniform parameter grid twice as fine (trapezoid rule on |P'|), inverted by interpolation."""
    cells = min(GRID_MAX, max(GRID_MIN, int(math.ceil(total / GRID_STEP))))
    fine = points if points is not None else cells * SUB
    s_fine = np.linspace(0.0, total, fine + 1)
    uu = np.linspace(0.0, 1.0, 2 * fine + 1)
    sp = np.hypot(*np.atleast_2d(curve.derivative(uu, 1)).T)
    s_u = np.concatenate([[0.0], np.cumsum(0.5 * (sp[1:] + sp[:-1]) * np.diff(uu))])
    return s_fine, np.interp(s_fine, s_u * (total / s_u[-1]), uu)


def time_optimal(curve, max_speed: float, max_accel: float, limits: Limits, dt: float | None = None) -> Profile:
    """The forward-backward pass over the fine arc-length grid (module doc); ConfigError when infeasible.

    With ``dt``, the held wheel speeds may change by at most max_wheel_accel dt between two steps wherever
    the steps' boundary falls (:func:`step_limit`), and the wheel accelerations are also checked as the
    controller sees them (differences of the held wheel speeds over dt): where they exceed max_wheel_accel,
    the speed limit there is lowered and the pass repeated (at most REPAIRS times). The wheel limits are
    used x (1 - ``limits.margin``).
    """
    total = float(curve.length())
    s_fine, u_fine = _grid(curve, total)
    g_fine, phi_fine = _direction(curve, limits.heading, u_fine)
    robot = limits.robot
    keep = 1.0 - limits.margin
    W = getattr(robot, "max_wheel_speed", None) if robot is not None else None
    A = getattr(robot, "max_wheel_accel", None) if robot is not None else None
    W, A = (None if W is None else W * keep), (None if A is None else A * keep)
    J = robot.jacobian() if robot is not None else np.zeros((4, 3))
    vmax_fine, _ = _zone_limits(s_fine, total, limits.zones, max_speed, max_accel)
    wheel_fine = np.full(len(s_fine), np.inf)
    if W is not None:
        need = np.max(np.abs(g_fine @ J.T), axis=1)  # wheel speed per unit path speed
        wheel_fine = W * (1.0 - 1e-7) / np.maximum(need, 1e-300)  # a hair inside: rounding never tips it over
    v_speed, v_wheel = _window_min(vmax_fine, SUB), _window_min(wheel_fine, SUB)
    s, u, g = s_fine[::SUB], u_fine[::SUB], g_fine[::SUB]
    width = max(max_speed * (dt or 0.0), 4.0 * float(s[1] - s[0]))
    dg = _slope(s_fine, g_fine, s, width)
    _, amax = _zone_limits(s, total, limits.zones, max_speed, max_accel)
    b, c = g @ J.T, dg @ J.T
    x_top = np.minimum(v_speed, v_wheel) ** 2
    G = integral(s_fine, g_fine, phi_fine)
    if A is not None and dt:
        x_top = np.minimum(x_top, step_limit(held_change(s_fine, G, s, width) @ J.T, A * dt))
    x_mvc = _accel_mvc(b, c, A, amax, x_top)
    low = int(np.argmin(x_mvc))
    if math.sqrt(x_mvc[low]) < MIN_SPEED:
        raise ConfigError(
            f"trajectory.heading: the wheel limits allow only {math.sqrt(x_mvc[low]):.2g} m/s of path speed "
            f"{_where(curve, s[low], total, u[low])}: the heading turns too fast there for "
            "robot.max_wheel_speed / max_wheel_accel; smooth the heading or raise the limits")
    for _ in range(REPAIRS + 1):
        x = _passes(curve, s, u, total, b, c, A, amax, x_mvc, limits)
        prof = _profile(curve, s, u, total, x, g, dg, x_mvc, (v_speed, v_wheel, amax))
        prof.s_fine, prof.G, prof.margin = s_fine, G, limits.margin
        scale = _sampled_excess(prof, J, A, dt, limits.end_speed) if (A is not None and dt) else None
        if scale is None:
            return prof
        x_mvc = np.minimum(x_mvc, scale)
    return prof


#: How often :func:`time_optimal` lowers the speed limit where the sampled wheel accelerations exceed it.
REPAIRS = 30


def _profile(curve, s, u, total, x, g, dg, x_mvc, lims) -> Profile:
    sd = np.sqrt(x)
    h = np.diff(s)
    pair = sd[:-1] + sd[1:]
    if np.any(pair <= 0.0):
        j = int(np.argmax(pair <= 0.0))
        raise ConfigError(f"trajectory.heading: the limits stop the robot {_where(curve, s[j], total, u[j])}; "
                          "raise robot.max_wheel_accel or smooth the heading")
    accel = np.diff(x) / (2.0 * h)
    T = np.concatenate([[0.0], np.cumsum(2.0 * h / pair)])
    return Profile(s=s, sd=sd, T=T, mvc=np.sqrt(x_mvc), binding=_binding(sd, accel, *lims), g=g, dg=dg, accel=accel)


def sample(prof: Profile, dt: float, end_speed: float = 0.0):
    """Sample times t_k = k dt up to the first t_N >= duration, the arc length there, and the mid-step arc
    length and path speed (the velocity a zero-order hold holds over step k; the last: ``end_speed``)."""
    n = max(1, int(math.ceil(prof.duration / dt - 1e-9)))
    t = np.arange(n + 1) * dt
    s, _ = prof.at(t)
    s_mid, v_mid = prof.at(t + 0.5 * dt)
    v_mid[-1] = end_speed
    return t, s, s_mid, v_mid


def _sampled_excess(prof: Profile, J, A: float, dt: float, end_speed: float):
    """None when the held wheel speeds' differences over dt stay within A; else the lowered x limit."""
    if prof.duration / dt > 2e6:
        return None  # _check_steps refuses it
    t, s, _, _ = sample(prof, dt, end_speed)
    _, twist = prof.held(t, dt, end_speed)
    w = twist @ J.T
    acc = np.max(np.abs(np.diff(w, axis=0)), axis=1) / dt
    if end_speed > 0.0:  # the path ends within the last step, not at rest: its mean is the part left, not a limit
        acc[-2:] = 0.0
    bad = np.flatnonzero(acc > A)
    if not len(bad):
        return None
    scale = np.full(len(prof.s), np.inf)
    ends = np.append(s, s[-1])
    for k in bad:  # steps k and k + 1 hold the means over [s_k, s_(k+2)]
        lo, hi = np.searchsorted(prof.s, [ends[k], ends[k + 2]])
        lo = max(lo - 1, 0)
        f = (0.97 * A / acc[k]) ** 2
        top = float(np.max(prof.sd[lo:hi + 1])) ** 2
        scale[lo:hi + 1] = np.minimum(scale[lo:hi + 1], f * top)
    return scale


def _passes(curve, s, u, total, b, c, A, amax, x_mvc, limits: Limits) -> np.ndarray:
    """Backward then forward integration on the phase plane; returns x = s_dot^2 at the nodes."""
    n = len(s)
    h = float(s[1] - s[0])
    x0, x1 = limits.start_speed ** 2, limits.end_speed ** 2
    for name, xv, j in (("start_speed", x0, 0), ("end_speed", x1, n - 1)):
        if xv > x_mvc[j] * (1 + 1e-9):
            raise ConfigError(
                f"trajectory.{name}: {math.sqrt(xv):g} m/s is above what the limits allow "
                f"{_where(curve, s[j], total, u[j])}: at most {math.sqrt(x_mvc[j]):.4g} m/s")
    al, mv = amax.tolist(), x_mvc.tolist()
    # each node's wheels that constrain the acceleration (|b| > 1e-12), found once for both passes
    wheels = [[(bi, ci) for bi, ci in zip(bj, cj) if abs(bi) > 1e-12] for bj, cj in zip(b.tolist(), c.tolist())] \
        if A is not None else [()] * n

    def bounds(j, xj):
        lo, hi = -al[j], al[j]
        for bi, ci in wheels[j]:
            p, q = (-A - ci * xj) / bi, (A - ci * xj) / bi
            if p > q:
                p, q = q, p
            if p > lo:  # max(lo, p), min(hi, q): the same picks (the first argument on ties and NaN)
                lo = p
            if q < hi:
                hi = q
        return lo, hi

    back = [0.0] * n
    back[-1] = x1
    for j in range(n - 2, -1, -1):
        lo, _ = bounds(j + 1, back[j + 1])
        back[j] = max(0.0, min(mv[j], back[j + 1] - 2.0 * h * lo))
    if x0 > back[0] * (1 + 1e-9):
        raise ConfigError(
            f"trajectory.start_speed: {math.sqrt(x0):g} m/s is too fast to brake in time for the limits further "
            f"along the path; at most {math.sqrt(back[0]):.4g} m/s {_where(curve, s[0], total, u[0])}")
    x = [0.0] * n
    x[0] = min(x0, back[0])
    for j in range(n - 1):
        _, hi = bounds(j, x[j])
        x[j + 1] = max(0.0, min(back[j + 1], x[j] + 2.0 * h * hi))
    return np.asarray(x)


def _binding(sd, accel, v_speed, v_wheel, amax) -> list:
    """The constraint that binds on each cell (for the figure): on a speed limit, or accelerating at a limit."""
    out = []
    tol = 1e-6
    for j in range(len(accel)):
        v = sd[j + 1]
        if v >= v_wheel[j + 1] * (1 - tol) and v_wheel[j + 1] < v_speed[j + 1]:
            out.append("wheel_speed")
        elif v >= v_speed[j + 1] * (1 - tol):
            out.append("speed")
        elif abs(abs(accel[j]) - amax[j]) <= 1e-6 * amax[j]:
            out.append("accel")
        else:
            out.append("wheel_accel")
    return out
