"""Time-varying-gain PID on the linearised kinematic error model (the paper's ref. [4]).

Thai, Ly, Dzung 2022 control a mecanum robot by a PID whose gains vary with the tracking
error; the paper (p. 10546) says those gains "are often assumed as the linear function of
the robot error". Their exact gains are not available; the schedule chosen here is in
docs/decisions.md#tv-pid.

The robot-frame error e = [e_xR, e_yR, e_phi] with the correction u = [vx_d, vy_d, Omega_d] - q
(q the commanded body twist, (vx_d, vy_d, Omega_d) the desired one in the desired robot frame)
obeys, linearised about the desired motion (e = 0, u = 0):

    de/dt = A(t) e + u,   A(t) = [[0, Omega_d, -vy_d], [-Omega_d, 0, vx_d], [0, 0, 0]]

(on a tangent heading vy_d = 0 and vx_d = V_d: the paper's A(t)).

The PID cancels the time-varying coupling A(t) e and closes three decoupled loops:

    u = -A(t) e - (K_p(e) e + K_i int e dt + K_d de/dt)
    q = [vx_d, vy_d, Omega_d] + A(t) e + K_p(e) e + K_i int e dt + K_d de/dt

so the linear closed loop is (1 + K_d) de_i/dt = -K_p,i e_i - K_i,i int e_i, stable for any
positive gains. K_p,i = min(kp_i + kp_slope_i |e_i|, kp_max) (``error`` schedule) or kp_i;
K_i,i = ki_i while |e_i| < i_zone_i and 0 outside (the integral is then reset, as WPILib's
iZone does), so the integral acts on the small persistent error, not the transient.
The rate de/dt is the backward difference of the measured error through a first-order
filter (time constant ``derivative_tau``). Anti-windup: the zone above; each integral state
is clamped to ``integral_limit``; and while the command would saturate the wheels (robot.max_wheel_speed)
an integral does not grow in magnitude (conditional integration).
"""

from __future__ import annotations

from dataclasses import dataclass

from mecanum.fields import check_field, spec
from mecanum.model.geometry import wrap_angle_scalar
from mecanum.controllers.reference import tracking_errors

__all__ = ["TVPIDController"]


@dataclass(frozen=True)
class PidConfig:
    """``[pid]``: the time-varying-gain PID baseline (the paper's ref. [4]; docs/decisions.md#tv-pid)."""

    schedule: str = spec("error", "str", "-",
                         "Proportional gain schedule: `error` (K_p,i = kp_i + kp_slope_i |e_i|, capped at kp_max) "
                         "or `constant` (K_p,i = kp_i).", choices=("constant", "error"))
    kp: list = spec([2.0, 2.0, 2.0], "floats3", "1/s", "Proportional base gains on e_xR, e_yR, e_phi.",
                    lo=0, hi=1000, lo_open=True)
    kp_slope: list = spec([20.0, 20.0, 20.0], "floats3", "1/(s m), 1/(s m), 1/(s rad)",
                          "Error slopes of the `error` schedule.", lo=0, hi=1e5)
    kp_max: float = spec(8.0, "float", "1/s", "Cap on every scheduled proportional gain (keeps K_p dt < 1).",
                         lo=0, hi=1000, lo_open=True)
    ki: list = spec([0.5, 0.5, 0.5], "floats3", "1/s^2", "Integral gains on e_xR, e_yR, e_phi.", lo=0, hi=1000)
    kd: list = spec([0.05, 0.05, 0.05], "floats3", "-", "Derivative gains on the filtered error rate.",
                    lo=0, hi=100)
    derivative_tau: float = spec(0.2, "float", "s", "Time constant of the first-order filter on the error rate.",
                                 lo=0, hi=10)
    integral_limit: list = spec([0.05, 0.05, 0.1], "floats3", "m s, m s, rad s",
                                "Anti-windup clamp on each integral state |int e_i dt|.", lo=0, hi=1e3,
                                lo_open=True)
    i_zone: list = spec([0.02, 0.02, 0.05], "floats3", "m, m, rad",
                        "Integral separation: an integral is reset and held at 0 while |e_i| >= i_zone_i.",
                        lo=0, hi=1e3, lo_open=True)


def _seq(v):
    """A tuple or numpy array as a list, for :func:`mecanum.fields.check_field`; anything else as given."""
    return list(v) if isinstance(v, (list, tuple)) or hasattr(v, "tolist") else v


class TVPIDController:
    """PID with error-scheduled proportional gains on the robot-frame error (module docstring).

    Parameters
    ----------
    kp, kp_slope : 3 floats
        Base gains (1/s) and error slopes (1/(s m), 1/(s m), 1/(s rad)) of K_p.
    kp_max : float
        Cap on each scheduled K_p (1/s).
    ki : 3 floats
        Integral gains (1/s^2).
    kd : 3 floats
        Derivative gains (dimensionless).
    derivative_tau : float
        Filter time constant of the error rate (s); 0 = raw backward difference.
    integral_limit : 3 floats
        Clamp on |int e_i dt| (m s, m s, rad s).
    i_zone : 3 floats
        Integral separation: while |e_i| >= i_zone_i (m, m, rad) that integral is held at zero.
    schedule : {"error", "constant"}
        Whether K_p depends on the error.
    """

    name = "pid"
    log_columns = ("kp1", "kp2", "kp3", "int_ex", "int_ey", "int_ephi", "antiwindup")

    def __init__(self, kp=(2.0, 2.0, 2.0), kp_slope=(20.0, 20.0, 20.0), kp_max=8.0, ki=(0.5, 0.5, 0.5),
                 kd=(0.05, 0.05, 0.05), derivative_tau=0.2, integral_limit=(0.05, 0.05, 0.1), schedule="error",
                 i_zone=(0.02, 0.02, 0.05)):

        kp, kp_slope, ki, kd = (check_field(PidConfig, f"pid.{n}", _seq(v)) for n, v in
                                (("kp", kp), ("kp_slope", kp_slope), ("ki", ki), ("kd", kd)))
        kp_max, derivative_tau = check_field(PidConfig, "pid.kp_max", kp_max), check_field(PidConfig, "pid.derivative_tau", derivative_tau)
        integral_limit, i_zone = check_field(PidConfig, "pid.integral_limit", _seq(integral_limit)), check_field(PidConfig, "pid.i_zone", _seq(i_zone))
        schedule = check_field(PidConfig, "pid.schedule", schedule)
        self.kp = tuple(float(v) for v in kp)
        self.kp_slope = tuple(float(v) for v in kp_slope) if schedule == "error" else (0.0, 0.0, 0.0)
        self.kp_max = float(kp_max)
        self.ki = tuple(float(v) for v in ki)
        self.kd = tuple(float(v) for v in kd)
        self.tau = float(derivative_tau)
        self.ilim = tuple(float(v) for v in integral_limit)
        self.izone = tuple(float(v) for v in i_zone)
        self.dt = 0.1
        self.robot = None
        self._beta = self.tau / (self.tau + self.dt)
        self._reset_state()

    def _reset_state(self):
        self.integral = (0.0, 0.0, 0.0)
        self.rate = (0.0, 0.0, 0.0)
        self.prev = None
        self._last = (0.0,) * len(self.log_columns)

    def reset(self, trajectory=None, robot=None) -> None:
        """Clear integral, rate filter and previous error; take dt (s) and the wheel limit."""
        if trajectory is not None:
            self.dt = float(trajectory.dt)
        self.robot = robot
        self._beta = self.tau / (self.tau + self.dt)  # filter pole of the discretised first-order lag
        self._reset_state()

    def _saturates(self, vx, vy, om) -> bool:
        r = self.robot
        if r is None or r.max_wheel_speed is None:
            return False
        inv_r, lo = 1.0 / r.wheel_radius, r.lever * om
        peak = max(abs(vx - vy - lo), abs(vx + vy + lo), abs(vx + vy - lo), abs(vx - vy + lo)) * inv_r
        return peak > r.max_wheel_speed

    def command(self, k, t, pose, ref):
        """Body twist (m/s, m/s, rad/s) for the measured pose (m, m, rad) and reference sample."""
        _, _, e2, e0, e1 = tracking_errors(pose, ref)
        vd, vyd, omd = ref[3], ref[4], ref[5]
        dt, b = self.dt, self._beta
        r0, r1, r2 = self.rate
        p = self.prev
        if p is not None:  # filtered backward difference of the error (heading difference wrapped)
            c = (1.0 - b) / dt
            r0 = b * r0 + c * (e0 - p[0])
            r1 = b * r1 + c * (e1 - p[1])
            r2 = b * r2 + c * wrap_angle_scalar(e2 - p[2])
        kp, ks, km = self.kp, self.kp_slope, self.kp_max
        k0 = min(kp[0] + ks[0] * abs(e0), km)
        k1 = min(kp[1] + ks[1] * abs(e1), km)
        k2 = min(kp[2] + ks[2] * abs(e2), km)
        o0, o1, o2 = self.integral
        lim = self.ilim
        iz = self.izone  # integral separation: outside its zone an integral is reset (WPILib's iZone)
        i0 = max(-lim[0], min(lim[0], o0 + e0 * dt)) if abs(e0) < iz[0] else 0.0
        i1 = max(-lim[1], min(lim[1], o1 + e1 * dt)) if abs(e1) < iz[1] else 0.0
        i2 = max(-lim[2], min(lim[2], o2 + e2 * dt)) if abs(e2) < iz[2] else 0.0
        ki, kd = self.ki, self.kd
        # q = q_dR + A(t) e + PID: the first terms cancel the linearised coupling
        px = vd + omd * e1 - vyd * e2 + k0 * e0 + kd[0] * r0
        py = vyd - omd * e0 + vd * e2 + k1 * e1 + kd[1] * r1
        pw = omd + k2 * e2 + kd[2] * r2
        vx, vy, om = px + ki[0] * i0, py + ki[1] * i1, pw + ki[2] * i2
        aw = 0
        if self._saturates(vx, vy, om):  # conditional integration: no integral grows while saturated
            if abs(i0) > abs(o0):
                i0, aw = o0, 1
            if abs(i1) > abs(o1):
                i1, aw = o1, 1
            if abs(i2) > abs(o2):
                i2, aw = o2, 1
            if aw:
                vx, vy, om = px + ki[0] * i0, py + ki[1] * i1, pw + ki[2] * i2
        self.integral = (i0, i1, i2)
        self.rate = (r0, r1, r2)
        self.prev = (e0, e1, e2)
        self._last = (k0, k1, k2, i0, i1, i2, aw)
        return vx, vy, om

    def log_values(self) -> tuple:
        return self._last


def from_config(cfg):
    p = cfg.pid
    return TVPIDController(p.kp, p.kp_slope, p.kp_max, p.ki, p.kd, p.derivative_tau, p.integral_limit, p.schedule,
                           p.i_zone)
