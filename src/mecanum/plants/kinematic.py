"""The kinematic plant (the paper's model): wheel speeds -> J+ -> exact SE(2) integration.

No slip, no inertia. Options model the scenarios of the benchmark suite: an ``actual``
robot whose geometry differs from the controller's (e.g. wheel-radius mismatch), a
first-order actuator lag, and sudden displacements ("pushes") at given times.
"""

from __future__ import annotations

import math
from math import cos, fmod, sin

import numpy as np

from mecanum.model.geometry import integrate_twist_rows
from mecanum.model.robot import Robot

__all__ = ["KinematicPlant", "kinematic_step_rows"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi  # (as mecanum.model.geometry)


class KinematicPlant:
    """Wheel speeds (rad/s) -> body twist by J+ -> pose by the SE(2) exponential (or Euler).

    Parameters
    ----------
    robot : Robot
        The robot's true geometry.
    integrator : {"exact", "euler"}
        Pose integration over one step.
    wheel_radii : 4 floats or None
        True radius of each wheel (m, FL, FR, RL, RR) when they differ from ``robot``'s
        (a mismatch the controller does not know of).
    lag_tau : float
        First-order actuator time constant (s); 0 means ideal wheels. Integrated exactly
        for wheel speed, with ``substeps`` pose sub-steps per control step.
    pushes : sequence of (t, dx, dy)
        Sudden world-frame displacements (m) applied at the first step starting at or after t (s).
    """

    log_columns = ("w_fl_act", "w_fr_act", "w_rl_act", "w_rr_act")

    def __init__(self, robot: Robot | None = None, integrator: str = "exact", wheel_radii=None,
                 lag_tau: float = 0.0, pushes=(), substeps: int = 10):
        self.robot = robot or Robot()
        self.exact = integrator == "exact"
        r = self.robot.wheel_radius
        self.radii = (r, r, r, r)
        self.lag_tau = 0.0
        self._substeps = int(substeps)
        self.substeps = 1
        self.pushes = []
        self.perturb(wheel_radii, lag_tau, pushes)
        self.pose = (0.0, 0.0, 0.0)
        self.t = 0.0
        self._w = (0.0, 0.0, 0.0, 0.0)
        self._theta = [0.0, 0.0, 0.0, 0.0]
        self._next_push = 0

    def perturb(self, wheel_radii=None, lag_tau=None, pushes=None) -> None:
        """Apply scenario options: true wheel radii (m, FL, FR, RL, RR), actuator lag (s), pushes (t, dx, dy)."""
        if wheel_radii is not None:
            self.radii = tuple(float(v) for v in wheel_radii)
        if lag_tau is not None:
            self.lag_tau = float(lag_tau)
            self.substeps = self._substeps if self.lag_tau > 0 else 1
        if pushes is not None:
            self.pushes = sorted((float(t), float(dx), float(dy)) for t, dx, dy in pushes)

    def reset(self, pose, rng=None):
        """Put the robot at ``pose`` (x, y, phi), wheels at rest, clock at 0."""
        self.pose = tuple(float(v) for v in pose)
        self.t = 0.0
        self._w = (0.0, 0.0, 0.0, 0.0)
        self._theta = [0.0, 0.0, 0.0, 0.0]
        self._next_push = 0
        return self.pose

    def wheel_angles(self) -> tuple[float, float, float, float]:
        """Each wheel's angle (rad, FL, FR, RL, RR) turned since reset: the commanded (lagged) speeds
        integrated, whatever the wheels' true radii; pushes turn no wheel."""
        return tuple(self._theta)

    def _twist(self, w):
        """Body twist of wheel speeds w on wheels of the true radii (J+ with per-wheel radius)."""
        r0, r1, r2, r3 = self.radii
        s0, s1, s2, s3 = w[0] * r0, w[1] * r1, w[2] * r2, w[3] * r3  # rim speeds
        lev = self.robot.lever
        return (0.25 * (s0 + s1 + s2 + s3), 0.25 * (-s0 + s1 + s2 - s3), 0.25 * (-s0 + s1 - s2 + s3) / lev)

    def step(self, wheels, dt):
        """Hold ``wheels`` (rad/s) for dt seconds; return the new pose.

        The arithmetic of :meth:`_twist` and of ``integrate_twist_scalar`` is written out on locals here and
        in :meth:`_lagged` (no call, no tuple per (sub-)step; ``-s0 + s1`` as ``s1 - s0``, the same IEEE
        operation, once for vy and omega; omega * dt once for the turn and the heading; the heading's
        ``fmod`` only outside [0, 2 pi), where it is not the identity): the same operations in the same
        order, tested bit for bit against those functions (tests/test_plant_copies.py)."""
        x, y, phi = self.pose
        if self.pushes:
            while self._next_push < len(self.pushes) and self.pushes[self._next_push][0] <= self.t + 1e-12:
                _, dx, dy = self.pushes[self._next_push]
                x, y = x + dx, y + dy
                self._next_push += 1
        if self.lag_tau <= 0.0:
            self._w = w = tuple(wheels)
            w0, w1, w2, w3 = w
            th = self._theta
            th[0] += w0 * dt
            th[1] += w1 * dt
            th[2] += w2 * dt
            th[3] += w3 * dt
            r0, r1, r2, r3 = self.radii
            s0 = w0 * r0
            s1 = w1 * r1
            s2 = w2 * r2
            s3 = w3 * r3
            d = s1 - s0
            vx = 0.25 * (s0 + s1 + s2 + s3)
            vy = 0.25 * (d + s2 - s3)
            g = 0.25 * (d - s2 + s3) / self.robot.lever * dt  # (omega) * dt
            if self.exact:
                if -1e-6 < g < 1e-6:
                    a = 1.0 - g * g / 6.0
                    b = g / 2.0 - g * g * g / 24.0
                else:
                    a = sin(g) / g
                    b = (1.0 - cos(g)) / g
                dxr = (a * vx - b * vy) * dt
                dyr = (b * vx + a * vy) * dt
            else:
                dxr = vx * dt
                dyr = vy * dt
            c = cos(phi)
            s = sin(phi)
            p = phi + g + _PI
            if not 0.0 <= p < _TWO_PI:  # (fmod of a number in [0, 2 pi) is that number: no call)
                p = fmod(p, _TWO_PI)
                if p < 0.0:
                    p += _TWO_PI
            p -= _PI
            if p <= -_PI:
                p += _TWO_PI
            x, y, phi = x + c * dxr - s * dyr, y + s * dxr + c * dyr, p
        else:
            x, y, phi = self._lagged(x, y, phi, wheels, dt)
        self.t += dt
        self.pose = (x, y, phi)
        return self.pose

    def _lagged(self, x, y, phi, wheels, dt):
        """The lagged wheels over one step in ``substeps`` pose sub-steps (exact first-order wheel
        response, mid-point wheel speeds per sub-step); updates the wheel state, returns the pose.
        (Written out as :meth:`step`'s ideal-wheel case is; one statement per value, no tuples; the functions
        and constants the sub-steps use in locals.)"""
        sin_, cos_, fmod_, pi, two_pi = sin, cos, fmod, _PI, _TWO_PI
        exact = self.exact
        n = self.substeps
        h = dt / n
        decay = math.exp(-h / self.lag_tau)
        r0, r1, r2, r3 = self.radii
        lev = self.robot.lever
        c0, c1, c2, c3 = wheels
        w0, w1, w2, w3 = self._w
        t0, t1, t2, t3 = self._theta
        for _ in range(n):
            n0 = c0 + (w0 - c0) * decay
            n1 = c1 + (w1 - c1) * decay
            n2 = c2 + (w2 - c2) * decay
            n3 = c3 + (w3 - c3) * decay
            m0 = 0.5 * (w0 + n0)
            m1 = 0.5 * (w1 + n1)
            m2 = 0.5 * (w2 + n2)
            m3 = 0.5 * (w3 + n3)
            w0 = n0
            w1 = n1
            w2 = n2
            w3 = n3
            t0 += m0 * h
            t1 += m1 * h
            t2 += m2 * h
            t3 += m3 * h
            s0 = m0 * r0
            s1 = m1 * r1
            s2 = m2 * r2
            s3 = m3 * r3
            d = s1 - s0
            vx = 0.25 * (s0 + s1 + s2 + s3)
            vy = 0.25 * (d + s2 - s3)
            g = 0.25 * (d - s2 + s3) / lev * h  # (omega) * h
            if exact:
                if -1e-6 < g < 1e-6:
                    a = 1.0 - g * g / 6.0
                    b = g / 2.0 - g * g * g / 24.0
                else:
                    a = sin_(g) / g
                    b = (1.0 - cos_(g)) / g
                dxr = (a * vx - b * vy) * h
                dyr = (b * vx + a * vy) * h
            else:
                dxr = vx * h
                dyr = vy * h
            c = cos_(phi)
            s = sin_(phi)
            p = phi + g + pi
            if not 0.0 <= p < two_pi:  # (as in step)
                p = fmod_(p, two_pi)
                if p < 0.0:
                    p += two_pi
            p -= pi
            if p <= -pi:
                p += two_pi
            x, y, phi = x + c * dxr - s * dyr, y + s * dxr + c * dyr, p
        self._w = (w0, w1, w2, w3)
        self._theta = [t0, t1, t2, t3]
        return x, y, phi

    def log_values(self):
        return self._w


def kinematic_step_rows(x, y, phi, wheels, radii, lever: float, dt: float, exact: bool = True, c=None, s=None):
    """:meth:`KinematicPlant.step` (no lag, no pushes) for B robots: poses as rows (B,), ``wheels``
    (4, B) rad/s, ``radii`` the true wheel radii (a float, or (4, B)); returns the new rows
    ``(x, y, phi)``, element by element the scalar twin's operations (``_twist``, then
    :func:`~mecanum.model.geometry.integrate_twist_rows`). ``c``, ``s``: cos, sin of phi if known."""
    S = wheels * radii  # rim speeds
    s0, s1, s2, s3 = S
    ns0 = -s0
    vx = 0.25 * np.add.reduce(S, axis=0)
    vy = 0.25 * (ns0 + s1 + s2 - s3)
    om = 0.25 * (ns0 + s1 - s2 + s3) / lever
    return integrate_twist_rows(x, y, phi, vx, vy, om, dt, exact, c, s)


def from_config(cfg, robot: Robot) -> KinematicPlant:
    """The registered factory (``simulation.plant = "kinematic"``): ``simulation.integrator`` from ``cfg``."""
    return KinematicPlant(robot, integrator=cfg.simulation.integrator)
