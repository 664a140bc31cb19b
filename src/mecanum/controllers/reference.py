"""The reference (supervisory) kinematic controller with time-varying gains (NOTES item 7).

Holonomic tracking law on the robot-frame error e_R = [e_x, e_y, e_phi], for the desired body
twist (vx_d, vy_d, Omega_d) given in the desired robot frame:

    V_x = vx_d cos(e_phi) - vy_d sin(e_phi) + K1 e_x
    V_y = vx_d sin(e_phi) + vy_d cos(e_phi) + K2 e_y,   Omega = Omega_d + K3 e_phi

(the desired velocity rotated by e_phi into the robot's frame, plus the feedback). With
V = 1/2 |e_R|^2 this gives dV/dt = -(K1 e_x^2 + K2 e_y^2 + K3 e_phi^2): exponentially stable
for any positive gains (docs/controllers.md derives it). With vy_d = 0 it is the paper's law
(vx_d = V_d). Its correction is u_r = [vx_d, vy_d, Omega_d] - [V_x, V_y, Omega].
The gains come from a schedule, a function of time and state; the default is the
error-dependent one (docs/decisions.md#gains).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mecanum.fields import spec

__all__ = ["ControllerConfig", "ConstantGains", "ErrorGains", "SpeedGains", "ReferenceController", "make_schedule", "tracking_errors",
           "schedule_rows", "robot_frame_errors_rows", "law_rows", "reference_speed"]

_TWO_PI = 2.0 * math.pi  # (as mecanum.model.geometry's wrap_angle_scalar)


@dataclass(frozen=True)
class ControllerConfig:
    """``[controller]``: which controller drives the robot, and the reference law's gains."""

    type: str = spec("nn", "str", "-", "Controller: `nn` (the paper's network), `reference`, `feedforward`, or a "
                                         "baseline: `nn_random`, `nn_learn_first`, `pid`, `holonomic`, `mpc` "
                                         "(docs/controllers.md).")
    schedule: str = spec("error", "str", "-",
                         "Reference-law gain schedule: `constant` (K_i = a_i), `error` (K_i = a_i + b_i |e_i|) "
                         "or `speed` (K_i = a_i + c_v V_d + c_w |Omega_d|); docs/decisions.md#gains.",
                         choices=("constant", "error", "speed"))
    a: list = spec([3.0, 3.0, 3.0], "floats3", "1/s", "Base gains a_1, a_2, a_3 of K_1, K_2, K_3 (x, y, heading).",
                   lo=0, hi=1000, lo_open=True)
    b: list = spec([5.0, 5.0, 5.0], "floats3", "1/(s m), 1/(s m), 1/(s rad)",
                   "Error slopes b_i of the `error` schedule: K_i = a_i + b_i |e_i|.", lo=0, hi=1e5)
    c_v: float = spec(5.0, "float", "1/m", "Speed coefficient of the `speed` schedule (gain per m/s of V_d).",
                      lo=0, hi=1e4)
    c_w: float = spec(1.0, "float", "1/rad", "Turn-rate coefficient of the `speed` schedule (gain per rad/s).",
                      lo=0, hi=1e4)


_DEFAULT = ControllerConfig()  # the schedules' defaults are the configuration table's


@dataclass(frozen=True)
class ConstantGains:
    """K_i = a_i: constant gains ``a`` = (a_1, a_2, a_3) in 1/s."""

    a: tuple[float, float, float] = tuple(_DEFAULT.a)

    def __call__(self, t, ex, ey, eph, vd, omd):
        """Gains (K1, K2, K3) in 1/s at time t (s) for robot-frame errors and reference speeds."""
        return self.a

    def gains_rows(self, er, vd, omd):
        """The gains for B rollouts: ``a`` a (3, B) array, ``er`` the (3, B) robot-frame errors."""
        return self.a


@dataclass(frozen=True)
class ErrorGains:
    """K_i = a_i + b_i |e_i|: stiffer the further the robot is off the path.

    ``a``: base gains (1/s); ``b``: slopes per unit error (1/(s m), 1/(s m), 1/(s rad)).
    """

    a: tuple[float, float, float] = tuple(_DEFAULT.a)
    b: tuple[float, float, float] = tuple(_DEFAULT.b)

    def __call__(self, t, ex, ey, eph, vd, omd):
        """Gains (K1, K2, K3) in 1/s."""
        a, b = self.a, self.b
        return a[0] + b[0] * abs(ex), a[1] + b[1] * abs(ey), a[2] + b[2] * abs(eph)

    def gains_rows(self, er, vd, omd):
        """The gains (3, B) for B rollouts: ``a``, ``b`` (3, B) arrays, ``er`` the (3, B) errors."""
        return self.a + self.b * np.abs(er)


@dataclass(frozen=True)
class SpeedGains:
    """K_i = a_i + c_v V_d + c_w |Omega_d|: stiffer when the path asks for more motion.

    ``a``: base gains (1/s); ``c_v``: added gain per m/s of V_d (1/m); ``c_w``: per rad/s of
    |Omega_d| (1/rad).
    """

    a: tuple[float, float, float] = tuple(_DEFAULT.a)
    c_v: float = _DEFAULT.c_v
    c_w: float = _DEFAULT.c_w

    def __call__(self, t, ex, ey, eph, vd, omd):
        """Gains (K1, K2, K3) in 1/s."""
        extra = self.c_v * abs(vd) + self.c_w * abs(omd)
        a = self.a
        return a[0] + extra, a[1] + extra, a[2] + extra

    def gains_rows(self, er, vd, omd):
        """The gains (3, B) for B rollouts: ``a`` (3, B), ``c_v``, ``c_w`` (B,) arrays."""
        return self.a + (self.c_v * abs(vd) + self.c_w * abs(omd))


def schedule_rows(kind: str, a, b, c_v, c_w):
    """The gain schedule ``kind`` (constant, error, speed) holding per-rollout arrays for
    :func:`law_rows`: ``a``, ``b`` (3, B), ``c_v``, ``c_w`` (B,)."""
    if kind == "constant":
        return ConstantGains(a)
    if kind == "error":
        return ErrorGains(a, b)
    return SpeedGains(a, c_v, c_w)


def make_schedule(controller_cfg):
    """The gain schedule named by a :class:`~mecanum.config.ControllerConfig`."""
    c = controller_cfg
    if c.schedule == "constant":
        return ConstantGains(tuple(c.a))
    if c.schedule == "error":
        return ErrorGains(tuple(c.a), tuple(c.b))
    return SpeedGains(tuple(c.a), c.c_v, c.c_w)


def tracking_errors(pose, ref):
    """World and robot-frame errors as floats: (e_x, e_y, e_phi, e_xR, e_yR) (eqs. 3-4)."""
    x, y, phi = pose
    ex = ref[0] - x
    ey = ref[1] - y
    eph = math.fmod(ref[2] - phi + math.pi, _TWO_PI)  # wrap_angle_scalar(ref[2] - phi), written out (no call)
    if eph < 0.0:
        eph += _TWO_PI
    eph -= math.pi
    if eph <= -math.pi:
        eph += _TWO_PI
    c, s = math.cos(phi), math.sin(phi)
    return ex, ey, eph, c * ex + s * ey, -s * ex + c * ey


def robot_frame_errors_rows(c, s, ex, ey, eph, out=None):
    """The robot-frame errors (3, B) (e_xR, e_yR, e_phi) of :func:`tracking_errors` for rows (B,)
    of cos/sin of the heading and world-frame errors; the scalar twin's operations."""
    er = np.empty((3,) + np.shape(ex)) if out is None else out
    np.multiply(c, ex, out=er[0])
    er[0] += s * ey
    np.multiply(-s, ex, out=er[1])
    er[1] += c * ey
    er[2] = eph
    return er


def reference_speed(vxd: float, vyd: float) -> float:
    """The desired speed |(vx_d, vy_d)| (m/s) the gain schedules see: |vx_d| exactly when vy_d = 0
    (the paper's V_d); sqrt(vx_d^2 + vy_d^2) otherwise (the C export computes it the same way)."""
    return abs(vxd) if vyd == 0.0 else math.sqrt(vxd * vxd + vyd * vyd)


def law_rows(schedule, er, vxd: float, vyd: float, omd: float):
    """:meth:`ReferenceController.law` for B rollouts: robot-frame errors ``er`` (3, B) and the
    reference body twist of this step -> rows (V_x, V_y, Omega); ``schedule`` from :func:`schedule_rows`."""
    ke = schedule.gains_rows(er, reference_speed(vxd, vyd), omd) * er
    eph = er[2]
    c, s = np.cos(eph), np.sin(eph)
    if vyd == 0.0:  # the paper's law, as it always was (no rows of zeros to add)
        return vxd * c + ke[0], vxd * s + ke[1], omd + ke[2]
    return vxd * c - vyd * s + ke[0], vxd * s + vyd * c + ke[1], omd + ke[2]


class ReferenceController:
    """The reference law alone driving the robot; also the supervisor of the neural controller.

    ``schedule``: a callable (t, e_x, e_y, e_phi, V_d, Omega_d) -> (K1, K2, K3) in 1/s (V_d the
    desired speed |(vx_d, vy_d)|), such as
    :class:`ConstantGains`, :class:`ErrorGains` (the default) or :class:`SpeedGains`.
    """

    name = "reference"
    log_columns = ("ur1", "ur2", "ur3")

    def __init__(self, schedule=None):
        self.schedule = schedule if schedule is not None else ErrorGains()
        self._last = (0.0, 0.0, 0.0)

    def reset(self, trajectory=None, robot=None) -> None:
        self._last = (0.0, 0.0, 0.0)

    def law(self, t, exr, eyr, eph, ref):
        """The law's command (V_x, V_y, Omega) for robot-frame errors (m, m, rad) at time t (s) and the
        reference sample ``ref`` = (x_d, y_d, phi_d, vx_d, vy_d, Omega_d)."""
        vxd, vyd, omd = ref[3], ref[4], ref[5]
        sch = self.schedule
        if type(sch) is ErrorGains:  # ErrorGains.__call__ written out (no call; it reads no reference speed)
            a, b = sch.a, sch.b
            k1, k2, k3 = a[0] + b[0] * abs(exr), a[1] + b[1] * abs(eyr), a[2] + b[2] * abs(eph)
        else:
            k1, k2, k3 = sch(t, exr, eyr, eph, reference_speed(vxd, vyd), omd)
        c, s = math.cos(eph), math.sin(eph)
        return vxd * c - vyd * s + k1 * exr, vxd * s + vyd * c + k2 * eyr, omd + k3 * eph

    def command(self, k, t, pose, ref):
        """Body twist (m/s, m/s, rad/s) for the measured pose and reference sample."""
        _, _, eph, exr, eyr = tracking_errors(pose, ref)
        vx, vy, om = self.law(t, exr, eyr, eph, ref)
        self._last = (ref[3] - vx, ref[4] - vy, ref[5] - om)
        return vx, vy, om

    def log_values(self):
        return self._last


def from_config(cfg) -> ReferenceController:
    """The registered factory: the reference law with the ``[controller]`` gain schedule."""
    return ReferenceController(make_schedule(cfg.controller))
