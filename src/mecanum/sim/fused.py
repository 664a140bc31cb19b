"""The fused closed loop: :meth:`Simulation.run <mecanum.sim.loop.Simulation.run>` of the paper's setting in
one Python loop on local floats, the same numbers as the general step bit for bit (docs/decisions.md#fused-step).

Taken automatically where it is exact (:func:`plan`): the paper's network controller where its fused kernel
is (:func:`mecanum.controllers.nn_fused.eligible`), the kinematic plant without actuator lag (any wheel
radii, pushes, exact or Euler integration), the true pose as the sensor (or none), with or without the
scenario's measurement noise, the command not timed. A step does what ``Simulation.step`` does, in its
order: measure (and check) the pose, the tracking errors, the controller's kernel, the saturated inverse
kinematics, the plant's exact SE(2) step; it logs only the numbers that vary (the reference columns, the
repeated ones and the plant's lagged wheel speeds are filled in by numpy afterwards).

Anything unusual hands the step to the general code: the first step (no previous good pose yet), a
measured pose that is non-finite or jumped, a step whose kernel guard does not pass (the exact guard then
stops, falls back or goes on). The fused loop writes its state into the simulation, controller, plant
and generator, the general ``Simulation.step`` does that one step, and the fused loop resumes.
``Result.info["fused_steps"]`` counts the steps it did.
"""

from __future__ import annotations

import math
from itertools import chain
from math import cos, fmod, sin

import numpy as np

from mecanum.controllers import nn_fused
from mecanum.controllers.neural import NeuralController
from mecanum.controllers.reference import tracking_errors
from mecanum.model.geometry import wrap_angle_scalar
from mecanum.model.network import param_names
from mecanum.model.robot import Robot, saturate_wheels
from mecanum.paths.trajectory import Trajectory
from mecanum.plants.kinematic import KinematicPlant
from mecanum.sensors.truth import TruthSensor

__all__ = ["plan", "FusedLoop", "stack_rows"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi  # (as mecanum.model.geometry's wrap_angle_scalar)
#: What a fused step logs, in this order (then the controller's state, and the measured pose under noise).
#: (ex, ey, the command and the cost are differences and products of these and the reference: numpy
#: redoes them, the same operations on the same doubles.)
_LOGGED = ("x", "y", "phi", "ephi", "exr", "eyr", "w_fl", "w_fr", "w_rl", "w_rr",
           "ur1", "ur2", "ur3", "un1", "un2", "un3")
_WIDTH = len(_LOGGED)
_WHEELS, _UR = _LOGGED.index("w_fl"), _LOGGED.index("ur1")  # where w_fl..w_rr and ur1..un3 start


def _accumulate(start: float, values, dt: float) -> float:
    """start + v_0 dt + v_1 dt + ..., added one after another (as the plant adds to its clock and wheel angles)."""
    a = np.empty(len(values) + 1)
    a[0] = start
    np.multiply(values, dt, out=a[1:])
    return float(np.add.accumulate(a)[-1])


def stack_rows(rows) -> np.ndarray:
    """``np.array(rows, dtype=float)`` of the general loop's row tuples: for rows of one length by one
    ``np.fromiter`` over them all (numpy's per-row work avoided; the same doubles)."""
    widths = set(map(len, rows))
    if len(widths) != 1:
        return np.array(rows, dtype=float)
    w = widths.pop()
    return np.fromiter(chain.from_iterable(rows), float, len(rows) * w).reshape(len(rows), w)


def plan(sim) -> FusedLoop | None:
    """The fused loop of ``sim`` (a Simulation) where it is exact, else None."""
    ctl, plant = sim.controller, sim.plant
    if (sim.time_controller or type(ctl) is not NeuralController or not nn_fused.eligible(ctl)
            or type(plant) is not KinematicPlant or plant.lag_tau > 0.0 or type(sim.robot) is not Robot
            or type(plant.robot) is not Robot or not (sim.sensor is None or type(sim.sensor) is TruthSensor)
            or type(sim.trajectory) is not Trajectory):
        return None
    return FusedLoop(sim)


class FusedLoop:
    """Steps of ``sim`` (see the module docstring): :meth:`run` does all N of them."""

    def __init__(self, sim):
        self.sim = sim
        ctl, plant, robot = sim.controller, sim.plant, sim.robot
        tr = sim.trajectory
        self.n = len(sim._refs) - 1
        self.flat: list[float] = []  # each fused step's varying numbers: _LOGGED, the controller's state
        # before the step (10 or 24 numbers), under noise the measured pose; one step after another
        self.segments: list[tuple[int, int]] = []  # the fused steps: ranges (first, last + 1)
        self.sym: bool | None = None
        self.live: list | None = None  # the state of the fused steps not yet written back (steps)
        self._consts = (sim._refs, float(tr.dt), sim.max_jump2, robot.lever, 1.0 / robot.wheel_radius,
                        robot.max_wheel_speed, *plant.radii, plant.robot.lever, plant.exact, ctl.world_input)
        self.noise = sim.noise

    def run(self, step, look, every: int) -> tuple[list[int], np.ndarray]:
        """Every step: fused where it can be, ``step()`` (the general step) where not; ``look(k)`` at the
        start of each block of ``every`` steps (the cancel hook). Returns (the steps done by ``step``,
        their rows as an array)."""
        gks, rows = [], []
        k, n = 0, self.n
        for b in range(0, n, every):
            try:
                look(b)
            except BaseException:
                self.flush()
                raise
            end = min(b + every, n)
            while k < end:
                k = self.steps(k, end)
                if k < end:
                    self.flush()
                    gks.append(k)
                    rows.append(step()[0])
                    k += 1
        self.flush()
        return gks, stack_rows(rows) if rows else np.zeros((0, 0))

    def steps(self, k0: int, stop: int) -> int:
        """Fused steps from k0 until ``stop`` or a step for the general code; returns the step it stopped
        at. The state stays in ``live`` (step, pose, good position, controller state, ...) from one call
        to the next until :meth:`flush` writes it back (:meth:`_store`)."""
        live = self.live or self._start(k0)
        if live is None:
            return k0
        sim = self.sim
        noise = None
        if self.noise is not None:
            rng_state = sim.rng.bit_generator.state
            noise = sim.rng.standard_normal((stop - k0, 3)).tolist()
        done = self._loop(k0, stop, noise, *live[2:10])
        k = done[0]
        live[2:9] = done[1:]
        if noise is not None and k < stop:  # the general step draws step k's noise itself
            sim.rng.bit_generator.state = rng_state
            sim.rng.standard_normal((k - k0, 3))
        live[1] = k
        return k

    def _start(self, k0: int):
        """The live state from the objects at step k0: [first step, step, x, y, phi, good x, good y,
        controller state, next push step, the controller's fused plan], or None (the general step goes)."""
        sim = self.sim
        ctl = sim.controller
        if sim._good is None:
            return None
        plan = ctl._plan if ctl._fp is ctl.net.params else ctl.fused(ctl.net.params)
        if plan is None or plan[7]:  # (the learn-then-act order is not this loop's)
            return None
        sym = plan[0] is nn_fused.kernel_sym
        if self.sym is not None and sym != self.sym:  # one state width per run in the log
            return None
        self.sym = sym
        self.width = _WIDTH + (10 if sym else 24) + (0 if self.noise is None else 3)
        self.live = [k0, k0, *sim.pose, *sim._good, ctl._fq, self._pushes(k0), plan]
        return self.live

    def flush(self) -> None:
        """Write the live state back into the simulation, plant and controller (if steps were done)."""
        live, self.live = self.live, None
        if live is not None and live[1] > live[0]:
            self._store(*live[:8], live[9])

    def _loop(self, k0, stop, noise, x, y, phi, gx, gy, q, push_at, plan):
        """The hot loop (module docstring) from step k0 at pose (x, y, phi), good position (gx, gy),
        controller state q: returns (the step it stopped at, the pose, the good position, the
        controller state, the next push step) there."""
        (refs, dt, j2, lev, inv_r, wmax, R0, R1, R2, R3, plev, exact, world) = self._consts
        kern, al, g, ob2, wbm = plan[0], self.sim.controller.net.learning_rate, plan[3], plan[4], plan[5]
        ext = self.flat.extend
        k = k0
        for k in range(k0, stop):
            xd, yd, phd, vxd, vyd, omd = refs[k]
            if noise is None:
                mx, my, mph = x, y, phi
            else:
                mx, my, mph = self.noisy(x, y, phi, *noise[k - k0])
            dx, dy = mx - gx, my - gy
            if not (dx * dx + dy * dy <= j2 and mph - mph == 0.0):  # non-finite or jumped: the general step
                break
            ex, ey = xd - x, yd - y
            eph = fmod(phd - phi + _PI, _TWO_PI)  # wrap_angle_scalar
            if eph < 0.0:
                eph += _TWO_PI
            eph -= _PI
            if eph <= -_PI:
                eph += _TWO_PI
            c, s = cos(phi), sin(phi)
            exr, eyr = c * ex + s * ey, -s * ex + c * ey
            if noise is None:
                q1, u0, u1, u2, r0, r1, r2, ok = kern(q, al, g, ex if world else exr, ey if world else eyr, eph, exr,
                                                      eyr, vxd, vyd, omd, ob2, wbm)
            else:  # the controller sees the measured pose
                q1, u0, u1, u2, r0, r1, r2, ok = self._noisy_kernel(k, mx, my, mph, q, al, plan)
            if not ok:  # the exact guard decides, in the general step
                break
            gx, gy = mx, my
            vx, vy, om = vxd - u0, vyd - u1, omd - u2
            lo = lev * om  # Robot.wheel_speeds_scalar
            vmv, vpv = vx - vy, vx + vy  # (vx - vy - lo is (vx - vy) - lo: shared, the same numbers)
            fl, fr, rl, rr = (vmv - lo) * inv_r, (vpv + lo) * inv_r, (vpv - lo) * inv_r, (vmv + lo) * inv_r
            if wmax is not None:
                fl, fr, rl, rr = saturate_wheels(fl, fr, rl, rr, wmax)
            ext((x, y, phi, eph, exr, eyr, fl, fr, rl, rr, r0, r1, r2, u0, u1, u2))
            ext(q)
            if noise is not None:
                ext((mx, my, mph))
            q = q1
            if k == push_at:
                x, y, push_at = self._push(k, x, y)
            s0, s1, s2, s3 = fl * R0, fr * R1, rl * R2, rr * R3  # KinematicPlant.step: _twist, integrate_twist_scalar
            n01 = -s0 + s1  # shared by the second and third sums, as above
            pvx, pvy, pom = 0.25 * (s0 + s1 + s2 + s3), 0.25 * (n01 + s2 - s3), 0.25 * (n01 - s2 + s3) / plev
            if exact:
                th = pom * dt
                if -1e-6 < th < 1e-6:  # abs(th) < 1e-6
                    a, b = 1.0 - th * th / 6.0, th / 2.0 - th * th * th / 24.0
                else:
                    a, b = sin(th) / th, (1.0 - cos(th)) / th
                dxr, dyr = (a * pvx - b * pvy) * dt, (b * pvx + a * pvy) * dt
            else:
                dxr, dyr = pvx * dt, pvy * dt
            x, y = x + c * dxr - s * dyr, y + s * dxr + c * dyr
            phi = fmod(phi + pom * dt + _PI, _TWO_PI)  # wrap_angle_scalar
            if phi < 0.0:
                phi += _TWO_PI
            phi -= _PI
            if phi <= -_PI:
                phi += _TWO_PI
        else:
            k = stop
        return k, x, y, phi, gx, gy, q, push_at

    def _noisy_kernel(self, k, mx, my, mph, q, al, plan):
        """The controller's kernel on the measured pose (mx, my, mph) of step k."""
        ref = self._consts[0][k]
        ex, ey, eph, exr, eyr = tracking_errors((mx, my, mph), ref)
        x0, x1 = (ex, ey) if self._consts[-1] else (exr, eyr)
        return plan[0](q, al, plan[3], x0, x1, eph, exr, eyr, ref[3], ref[4], ref[5], plan[4], plan[5])

    def noisy(self, x, y, phi, n0, n1, n2):
        """The measured pose under the scenario's noise (``Simulation.step``'s measurement), standard normals n."""
        sxy, sphi = self.noise
        return x + sxy * n0, y + sxy * n1, wrap_angle_scalar(phi + sphi * n2)

    def _pushes(self, k0: int) -> int:
        """The first step from k0 at which the plant applies a push, or -1 (and ``_due``: {step: its pushes
        (dx, dy)}), by ``KinematicPlant.step``'s test on its clock, which adds dt once a step."""
        plant, dt = self.sim.plant, self._consts[1]
        todo, i, t, due = plant.pushes, plant._next_push, plant.t, {}
        for k in range(k0, self.n):
            if i >= len(todo):
                break
            while i < len(todo) and todo[i][0] <= t + 1e-12:
                due.setdefault(k, []).append(todo[i][1:])
                i += 1
            t += dt
        self._due = due
        return min(due) if due else -1

    def _push(self, k: int, x: float, y: float):
        """The pose after step k's pushes, and the next step with a push (or -1)."""
        for dx, dy in self._due[k]:
            x, y = x + dx, y + dy
        later = [j for j in self._due if j > k]
        return x, y, (min(later) if later else -1)

    def _store(self, k0, k, x, y, phi, gx, gy, q, plan):
        """Write the state after fused steps k0..k-1 into the simulation, plant and controller."""
        sim, plant, ctl = self.sim, self.sim.plant, self.sim.controller
        dt, flat, m, width = self._consts[1], self.flat, k - k0, self.width
        self.segments.append((k0, k))
        last = flat[-width:]  # the last fused step's numbers (the flat layout: _LOGGED, state, measured)
        sim.k, sim.pose, sim._good = k, (x, y, phi), (gx, gy)
        sim.measured = tuple(last[-3:]) if self.noise is not None else tuple(last[0:3])
        plant.pose = sim.pose
        plant.t = _accumulate(plant.t, np.ones(m), dt)
        plant._next_push += sum(len(v) for j, v in self._due.items() if j < k)
        plant._w = tuple(last[_WHEELS:_WHEELS + 4])
        base = len(flat) - m * width
        plant._theta = [_accumulate(th, flat[base + _WHEELS + i::width], dt) for i, th in enumerate(plant._theta)]
        before = last[_WIDTH:_WIDTH + (10 if self.sym else 24)]
        p = nn_fused.expand(q) if self.sym else q
        ctl.net.params = ctl._fp = p
        ctl._fq, ctl._plan = q, plan
        r0, r1, r2, u0, u1, u2 = last[_UR:_UR + 6]
        s0, s1, s2 = u0 - r0, u1 - r1, u2 - r2
        ctl._last = (r0, r1, r2, u0, u1, u2, 0.5 * (s0 * s0 + s1 * s1 + s2 * s2), 0,
                     *(nn_fused.expand(before) if self.sym else before))

    @property
    def count(self) -> int:
        """How many steps the fused loop did."""
        return sum(b - a for a, b in self.segments)

    def assemble(self, columns, gks, rows) -> np.ndarray:
        """The (N, len(columns)) log: the general steps' ``rows`` at steps ``gks``, the fused steps filled
        from their logged numbers and the trajectory (the columns every step repeats)."""
        n, tr = self.n, self.sim.trajectory
        data = np.empty((n, len(columns)))
        if gks:
            data[gks] = rows
        if not self.segments:
            return data
        col = {c: i for i, c in enumerate(columns)}
        state = list(nn_fused.SYM_INDEX) if self.sym else list(range(24))
        meas = [0, 1, 2] if self.noise is None else [self.width - 3, self.width - 2, self.width - 1]
        logged = _runs([(col[c], j) for j, c in enumerate(_LOGGED)] + [(col["ephir"], 3)]
                       + [(col[c], _WIDTH + j) for c, j in zip(param_names(3), state)]
                       + [(col[c], j) for c, j in zip(("x_meas", "y_meas", "phi_meas"), meas)])
        a = np.fromiter(self.flat, float, len(self.flat)).reshape(-1, self.width)
        ref = np.column_stack([np.arange(n) * tr.dt] + [np.asarray(v, dtype=float)[:n] for v in (
            tr.x, tr.y, tr.phi, tr.v, tr.omega, tr.vx, tr.vy)])
        refs = _runs([(col[c], j) for j, c in enumerate(("t", "x_d", "y_d", "phi_d", "v_d", "omega_d", "vx_d",
                                                         "vy_d"))])
        held = _runs([(col[c], col[w]) for c, w in zip(KinematicPlant.log_columns, ("w_fl", "w_fr", "w_rl", "w_rr"))])
        o = 0
        for k0, k1 in self.segments:
            block, m = data[k0:k1], k1 - k0
            for dst, src in logged:
                block[:, dst] = a[o:o + m, src]
            for dst, src in refs:
                block[:, dst] = ref[k0:k1, src]
            block[:, [col["pose_fault"], col["guard"]]] = 0.0
            for dst, src in held:  # the plant logs the wheel speeds it held last (the step before's)
                block[:, dst] = data[k0 - 1:k1 - 1, src]
            _derived(block, col)
            o += m
        return data


def _derived(block, col) -> None:
    """The columns a fused step does not log, from those it does (the loop's operations, in order)."""
    for out, a, b in (("ex", "x_d", "x"), ("ey", "y_d", "y"), ("vx_cmd", "vx_d", "un1"), ("vy_cmd", "vy_d", "un2"),
                      ("omega_cmd", "omega_d", "un3")):
        np.subtract(block[:, col[a]], block[:, col[b]], out=block[:, col[out]])
    s0, s1, s2 = (block[:, col[u]] - block[:, col[r]] for u, r in (("un1", "ur1"), ("un2", "ur2"), ("un3", "ur3")))
    block[:, col["cost"]] = 0.5 * (s0 * s0 + s1 * s1 + s2 * s2)


def _runs(pairs):
    """(destination, source) column pairs as runs of slices: [(slice, slice)] that copy the same."""
    runs = []
    for d, s in sorted(pairs):
        if runs and runs[-1][0][1] == d and runs[-1][1][1] == s:
            runs[-1] = ((runs[-1][0][0], d + 1), (runs[-1][1][0], s + 1))
        else:
            runs.append(((d, d + 1), (s, s + 1)))
    return [(slice(*d), slice(*s)) for d, s in runs]
