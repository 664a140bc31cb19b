"""The baseline commands against their statement with the calls they make, bit for bit (docs/decisions.md#baseline-commands).

:func:`_pid_as_written` and :func:`_holonomic_as_written` restate ``TVPIDController.command`` and
``HolonomicController.command`` with ``tracking_errors``, ``wrap_angle_scalar`` and ``_saturates`` as calls;
``ReferenceController.command`` is compared with ``tracking_errors`` and its ``law``. (Round five wrote those
calls out inside the commands and took the copies back out: about 0.5 % of the bench's CPU. These tests hold
whichever way a command is written; the MPC's errors: tests/test_baselines.py.)
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from mecanum.controllers.holonomic import HolonomicController
from mecanum.controllers.pid import TVPIDController
from mecanum.controllers.reference import tracking_errors
from mecanum.model.geometry import wrap_angle_scalar
from mecanum.model.robot import Robot


def _bits(values) -> list:
    return [struct.pack("<d", float(v)) for v in values]


def _pid_as_written(self, k, t, pose, ref):
    """TVPIDController.command as written with its calls (tracking_errors, wrap_angle_scalar, _saturates)."""
    _, _, e2, e0, e1 = tracking_errors(pose, ref)
    vd, vyd, omd = ref[3], ref[4], ref[5]
    dt, b = self.dt, self._beta
    r0, r1, r2 = self.rate
    p = self.prev
    if p is not None:
        c = (1.0 - b) / dt
        r0 = b * r0 + c * (e0 - p[0])
        r1 = b * r1 + c * (e1 - p[1])
        r2 = b * r2 + c * wrap_angle_scalar(e2 - p[2])
    kp, ks, km = self.kp, self.kp_slope, self.kp_max
    k0 = min(kp[0] + ks[0] * abs(e0), km)
    k1 = min(kp[1] + ks[1] * abs(e1), km)
    k2 = min(kp[2] + ks[2] * abs(e2), km)
    o0, o1, o2 = self.integral
    lim, iz = self.ilim, self.izone
    i0 = max(-lim[0], min(lim[0], o0 + e0 * dt)) if abs(e0) < iz[0] else 0.0
    i1 = max(-lim[1], min(lim[1], o1 + e1 * dt)) if abs(e1) < iz[1] else 0.0
    i2 = max(-lim[2], min(lim[2], o2 + e2 * dt)) if abs(e2) < iz[2] else 0.0
    ki, kd = self.ki, self.kd
    px = vd + omd * e1 - vyd * e2 + k0 * e0 + kd[0] * r0
    py = vyd - omd * e0 + vd * e2 + k1 * e1 + kd[1] * r1
    pw = omd + k2 * e2 + kd[2] * r2
    vx, vy, om = px + ki[0] * i0, py + ki[1] * i1, pw + ki[2] * i2
    aw = 0
    if self._saturates(vx, vy, om):
        if abs(i0) > abs(o0):
            i0, aw = o0, 1
        if abs(i1) > abs(o1):
            i1, aw = o1, 1
        if abs(i2) > abs(o2):
            i2, aw = o2, 1
        if aw:
            vx, vy, om = px + ki[0] * i0, py + ki[1] * i1, pw + ki[2] * i2
    self.integral, self.rate, self.prev = (i0, i1, i2), (r0, r1, r2), (e0, e1, e2)
    self._last = (k0, k1, k2, i0, i1, i2, aw)
    return vx, vy, om


def _holonomic_as_written(self, k, t, pose, ref):
    """HolonomicController.command as written with its calls (wrap_angle_scalar twice)."""
    x, y, phi = pose
    xd, yd, phd, vd, vyd, omd = ref
    ex, ey, eth = xd - x, yd - y, wrap_angle_scalar(phd - phi)
    dt, lim = self.dt, self.ilim
    i0, i1, i2 = self.integral
    i0 = max(-lim, min(lim, i0 + ex * dt))
    i1 = max(-lim, min(lim, i1 + ey * dt))
    i2 = max(-lim, min(lim, i2 + eth * dt))
    p = self.prev
    if p is None:
        d0 = d1 = d2 = 0.0
    else:
        d0, d1, d2 = (ex - p[0]) / dt, (ey - p[1]) / dt, wrap_angle_scalar(eth - p[2]) / dt
    kp, ki, kd = self.gxy
    ff, ffy = self.ff * vd, self.ff * vyd
    cd, sd = math.cos(phd), math.sin(phd)
    vxw = ff * cd - ffy * sd + kp * ex + ki * i0 + kd * d0
    vyw = ff * sd + ffy * cd + kp * ey + ki * i1 + kd * d1
    hp, hi, hd = self.gth
    om = self.ff * omd + hp * eth + hi * i2 + hd * d2
    self.integral, self.prev = (i0, i1, i2), (ex, ey, eth)
    self._last = (vxw, vyw)
    c, s = math.cos(phi), math.sin(phi)
    return c * vxw + s * vyw, -s * vxw + c * vyw, om


class _Traj:
    dt = 0.02


PI = math.pi
EDGES = [0.0, -0.0, PI, -PI, 3 * PI, -3 * PI, math.nextafter(PI, 0), math.nextafter(-PI, 0), math.nextafter(PI, 4),
         1e-300, -1e-300]


def _steps(rng, n=400):
    """(pose, ref) pairs: small and large errors, headings at the wrap's edges, signed zeros, big speeds."""
    for i in range(n):
        ref = tuple(rng.normal(0.0, 1.0, 6).tolist())
        scale = (1e-3, 0.01, 0.3, 3.0)[i % 4]
        pose = tuple((np.array(ref[:3]) + rng.normal(0.0, scale, 3)).tolist())
        if rng.random() < 0.25:
            pose = (pose[0], pose[1], EDGES[int(rng.integers(len(EDGES)))])
        if rng.random() < 0.1:
            ref = (ref[0], ref[1], EDGES[int(rng.integers(len(EDGES)))], 0.0, -0.0, 0.0)
        if rng.random() < 0.2:
            ref = ref[:3] + tuple(v * 20.0 for v in ref[3:])  # wheel-saturating speeds
        yield pose, ref


@pytest.mark.parametrize("limit", [None, 8.0, 30.0])
@pytest.mark.parametrize("schedule", ["error", "constant"])
def test_pid_command_is_as_written(limit, schedule):
    rng = np.random.default_rng(11)
    robot = Robot(max_wheel_speed=limit)
    fast, slow = (TVPIDController(schedule=schedule, ki=(5.0, 5.0, 5.0), i_zone=(1.0, 1.0, 1.0)) for _ in range(2))
    for ctl in (fast, slow):
        ctl.reset(_Traj(), robot)
    aws = 0
    for k, (pose, ref) in enumerate(_steps(rng)):
        a, b = fast.command(k, 0.02 * k, pose, ref), _pid_as_written(slow, k, 0.02 * k, pose, ref)
        assert _bits(a) == _bits(b)
        assert _bits(fast.log_values()) == _bits(slow.log_values())
        assert _bits(fast.integral + fast.rate + fast.prev) == _bits(slow.integral + slow.rate + slow.prev)
        aws += slow._last[-1]
    assert (aws > 0) == (limit is not None)  # the saturation branch was taken (with a limit)


@pytest.mark.parametrize("gains", [(3.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.1, True), (2.0, 0.5, 0.1, 1.5, 0.4, 0.2, 0.05, False)])
def test_holonomic_command_is_as_written(gains):
    rng = np.random.default_rng(12)
    fast, slow = HolonomicController(*gains), HolonomicController(*gains)
    for ctl in (fast, slow):
        ctl.reset(_Traj(), None)
    for k, (pose, ref) in enumerate(_steps(rng)):
        a, b = fast.command(k, 0.02 * k, pose, ref), _holonomic_as_written(slow, k, 0.02 * k, pose, ref)
        assert _bits(a) == _bits(b)
        assert _bits(fast.log_values()) == _bits(slow.log_values())
        assert _bits(fast.integral + fast.prev) == _bits(slow.integral + slow.prev)


def test_copies_raise_as_the_calls_do():
    """A non-finite heading: fmod's ValueError, from the written-out copies as from the calls."""
    for ctl, written in ((TVPIDController(), _pid_as_written), (HolonomicController(), _holonomic_as_written)):
        ctl.reset(_Traj(), Robot())
        for f in (ctl.command, lambda *a: written(ctl, *a)):
            with pytest.raises(ValueError):
                f(0, 0.0, (0.0, 0.0, math.inf), (0.0, 0.0, 0.0, 0.3, 0.0, 0.1))


def test_reference_command_is_its_calls():
    """ReferenceController.command with ErrorGains (tracking_errors and the law written out) against the
    same law whose schedule is called (a subclass of ErrorGains: the command calls tracking_errors and law)."""
    from mecanum.controllers.reference import ErrorGains, ReferenceController

    class Called(ErrorGains):
        pass

    rng = np.random.default_rng(13)
    for a, b in [((3.0, 3.0, 3.0), (5.0, 5.0, 5.0)), ((1.0, 2.0, 0.5), (0.0, 4.0, 0.25))]:
        fast, slow = ReferenceController(ErrorGains(a, b)), ReferenceController(Called(a, b))
        for k, (pose, ref) in enumerate(_steps(rng)):
            assert _bits(fast.command(k, 0.0, pose, ref)) == _bits(slow.command(k, 0.0, pose, ref))
            assert _bits(fast.log_values()) == _bits(slow.log_values())
        for ctl in (fast, slow):
            with pytest.raises(ValueError):
                ctl.command(0, 0.0, (0.0, 0.0, math.inf), (0.0, 0.0, 0.0, 0.3, 0.0, 0.1))


# --- a subclass' own methods are called, as before the copies (review of round five) ---------------------

def test_reference_subclass_law_is_called():
    from mecanum.controllers.reference import ReferenceController

    class MyRef(ReferenceController):
        def law(self, t, exr, eyr, eph, ref):
            return (42.0, 0.0, 0.0)

    assert MyRef().command(0, 0.0, (0.0, 0.0, 0.0), (0.1, 0.0, 0.0, 0.2, 0.0, 0.0)) == (42.0, 0.0, 0.0)
    # the class's own law keeps the written-out copy, with the same numbers as law itself
    ref = ReferenceController()
    pose, r = (0.01, -0.02, 0.03), (0.1, 0.05, 0.2, 0.3, 0.0, 0.1)
    _, _, eph, exr, eyr = tracking_errors(pose, r)
    assert _bits(ref.command(0, 0.0, pose, r)) == _bits(ref.law(0.0, exr, eyr, eph, r))


@pytest.mark.parametrize("limit", [None, 100.0])
def test_pid_subclass_saturates_is_called(limit):
    calls = []

    class Always(TVPIDController):
        def _saturates(self, vx, vy, om):
            calls.append((vx, vy, om))
            return True

    class Trace:
        dt = 0.05

    ctl, twin = Always(), Always()
    for c in (ctl, twin):
        c.reset(Trace(), Robot(max_wheel_speed=limit))
    for k in range(4):
        pose, ref = (0.01 * k, -0.3, 0.2), (0.4, 0.05, 0.0, 0.2, 0.0, 0.0)
        got = ctl.command(k, 0.05 * k, pose, ref)
        want = _pid_as_written(twin, k, 0.05 * k, pose, ref)
        assert _bits(got) + _bits(ctl.log_values()) == _bits(want) + _bits(twin.log_values())
    assert len(calls) == 8  # called at every step by both, with or without a wheel limit


def test_network_order_changed_between_steps():
    """learn_first toggled between commands (no reset): the same numbers as the general code, no stale kernel."""
    from mecanum.controllers import nn_fused
    from mecanum.controllers.neural import NeuralController

    def commands(fused: bool):
        ctl = NeuralController()
        if not fused:
            ctl.fused = lambda p: None  # the general code at every step
        out = []
        for k, lf in enumerate([False, True, True, False, True, False, False]):
            ctl.learn_first = lf
            out.append(ctl.command(k, 0.05 * k, (0.01 * k, -0.02, 0.03), (0.1, 0.05, 0.2, 0.3, 0.1, 0.2)))
            out.append(ctl.log_values())
        return [v for row in out for v in row]

    assert nn_fused is not None
    assert _bits(commands(True)) == _bits(commands(False))
