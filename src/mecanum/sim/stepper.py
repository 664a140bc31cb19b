"""The general control step of :class:`~mecanum.sim.loop.Simulation`, for one step or many in one loop.

:func:`advance` is what ``Simulation.step`` does (docs in :mod:`mecanum.sim.loop`: measure and check the
pose, the controller's command, timed when asked, the saturated inverse kinematics, the log row, the
plant's step), written once as a loop over steps on local variables: attribute look-ups, the pose
check's call and the robot's IK call are done once per call of :func:`advance` instead of once per step
(docs/decisions.md#general-step-loop). ``Simulation.step`` is ``tuple(advance(sim, 1))``; ``Simulation.run``
(where the fused loop does not apply, e.g. the bench, which times every command) advances a block of
:data:`~mecanum.sim.loop.CANCEL_EVERY` steps per call, each row packed into the run's
:class:`~mecanum.sim.rows.RowLog` as it is made. The operations and their order are the step's, so the
numbers are the same bit for bit.
"""

from __future__ import annotations

import math
import struct
import time
from math import cos, fmod, sin

from mecanum.errors import PoseError
from mecanum.model.geometry import wrap_angle_scalar
from mecanum.model.robot import Robot, saturate_wheels
from mecanum.plants.kinematic import KinematicPlant
from mecanum.sensors.truth import TruthSensor
from mecanum.sim.rows import RowLog

__all__ = ["advance", "pose_problem", "pose_error_message"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi  # (as mecanum.model.geometry's wrap_angle_scalar)


def pose_problem(x: float, y: float, phi: float, good, max_jump2: float, motion: float = 0.0) -> str | None:
    """What is wrong with a measured pose, or None: non-finite, or farther than sqrt(max_jump2) (m)
    from the previous good measured position ``good`` (x, y) (None at the first step);
    ``motion`` is the part of that allowance that is the step's expected motion
    (:func:`mecanum.sim.loop.step_motion`)."""
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(phi)):
        return "is not finite"
    if good is not None and ((x - good[0]) * (x - good[0]) + (y - good[1])
                             * (y - good[1])) > max_jump2:  # products: inf, never OverflowError
        lim = math.sqrt(max_jump2)
        return (f"jumped {math.hypot(x - good[0], y - good[1]):.3g} m from the previous measurement, more than "
                f"a step allows ({motion:.3g} m of motion at twice the trajectory's top speed plus "
                f"simulation.max_pose_jump = {lim - motion:.6g} m; raise simulation.max_pose_jump if the robot "
                "really moves that far)")
    return None


def pose_error_message(k: int, x: float, y: float, phi: float, problem: str) -> str:
    """The message of the PoseError of step k (both loops)."""
    return (f"step {k}: measured pose ({x:.6g}, {y:.6g}, {phi:.6g}) {problem}; no command sent "
            "(set simulation.on_bad_pose = \"hold\" to stop the wheels and go on)")


def _wheels(robot):
    """(``robot.wheel_speeds_scalar``, None, None, None), or (None, lever, 1 / wheel radius, max wheel speed)
    when it is the model :class:`Robot`'s: then the loop does its operations on these constants."""
    if type(robot) is not Robot:
        return robot.wheel_speeds_scalar, None, None, None
    return None, robot.lever, 1.0 / robot.wheel_radius, robot.max_wheel_speed


def _predraw(sim, n: int):
    """(the standard normals of the next ``n`` steps' noise as lists of 3 floats, the generator's state
    before, the first step), or (None, None, first) when each step draws its own. Drawn in one call when
    nothing but the noise draws from the run's generator during the steps (the kinematic plant does not):
    the same numbers as one ``standard_normal(3)`` per step, as Python floats."""
    if sim.noise is None or n < 2 or type(sim.plant) is not KinematicPlant:
        return None, None, sim.k
    state = sim.rng.bit_generator.state
    return sim.rng.standard_normal((n, 3)).tolist(), state, sim.k


def _log_values(part, what: str):
    """``part.log_values``; for a component not of mecanum's own (a user's), checked at every call to give
    one value per name of its ``log_columns`` (or none: a controller's row before its first command), so
    that no row is shifted into another's columns in the flat log. Mecanum's own give rows of their width
    by construction (tested), unchecked."""
    values = part.log_values
    if type(part).__module__.startswith("mecanum."):
        return values
    width = len(getattr(part, "log_columns", ()))

    def checked():
        row = values()
        if len(row) != width and len(row) != 0:
            raise ValueError(f"simulation: the {what} {type(part).__name__}'s log_values() gave {len(row)} values "
                             f"for its {width} log_columns")
        return row

    return checked


def _parts(sim) -> tuple:
    """What :func:`advance` reads of ``sim`` once per call (see its first line)."""
    ctl, plant, noise = sim.controller, sim.plant, sim.noise
    sensor = None if type(sim.sensor) is TruthSensor else sim.sensor  # (its measure returns the true pose)
    return (ctl, plant, sim.rng, sensor, sim._refs, sim._speeds, sim.trajectory.dt, ctl.command,
            _log_values(ctl, "controller"), _log_values(plant, "plant"), plant.step, noise, sim.hold_on_bad_pose, sim.max_jump2, sim.motion,
            *(noise if noise is not None else (0.0, 0.0)), sim.time_controller, sim._ns.append, time.perf_counter_ns,
            *_wheels(sim.robot))


def _sink(out):
    """(what :func:`advance` returns, the list extend of its rows or None, the RowLog's pack, buffer, offset
    and row size or Nones) for ``out``: None (a new list), a list, or a :class:`~mecanum.sim.rows.RowLog`."""
    if type(out) is not RowLog:
        flat = [] if out is None else out
        return flat, flat.extend, None, None, 0, 0
    if out.pack is None:  # (spilled in an earlier block: the flat list goes on)
        return out, out.flat.extend, None, None, 0, 0
    return out, None, out.pack, out.buf, out.offset, out.size


def _held(ctl_log, ctl) -> tuple:
    """A held bad pose's command, wheel speeds, fault flag and controller log values (see :func:`advance`)."""
    return 0.0, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0), 1.0, ctl_log() or (0.0,) * len(ctl.log_columns)


def _write_back(sim, k: int, pose, measured, good, log: RowLog | None, offset: int, rewind) -> None:
    """:func:`advance`'s state into ``sim`` (and the packed length into ``log``, a RowLog still packing).
    ``rewind``: None, or (the generator, its state before the block's pre-drawn noise (:func:`_predraw`), the
    steps that took theirs) when the block stopped early: the generator is left as if drawn step by step (the
    step that raised drew its noise before the pose check)."""
    sim.k, sim.pose, sim.measured, sim._good = k, pose, measured, good
    if log is not None:
        log.offset = offset
    if rewind is not None:
        rng, state, used = rewind
        rng.bit_generator.state = state
        rng.standard_normal((used, 3))


def advance(sim, n: int, out: list | RowLog | None = None) -> list | RowLog:
    """Take the next ``n`` control steps of ``sim`` (a Simulation, reset); give their log rows' values, row after
    row, to ``out``: a list (a new one when None; flat) or a :class:`~mecanum.sim.rows.RowLog` (each row packed);
    return it. The simulation's state (step, true pose, last measured pose, last good position) is written
    back when it returns or raises (PoseError, DivergenceError, ...), as after the steps done."""
    (ctl, plant, rng, sensor, refs, speeds, dt, command, ctl_log, plant_log, plant_step, noise, hold, j2, motion,
     sxy, sphi, timed, ns, stamp, ik, lever, inv_r, wmax) = _parts(sim)
    nxt, pose, measured = sim.k, sim.pose, sim.measured
    seen, (gx, gy) = sim._good is not None, sim._good or (0.0, 0.0)  # a good position so far: the last one
    draws, state, first = _predraw(sim, n)
    used = 0  # of the pre-drawn steps' noise, how many steps have taken theirs
    flat, ext, pack, buf, off, size = _sink(out)
    try:
        for k in range(nxt, nxt + n):
            t = k * dt
            ref = refs[k]
            x, y, phi = pose  # 1. the measured pose (the sensor's, plus the noise)
            if sensor is not None:
                x, y, phi = sensor.measure(pose, plant.wheel_angles() if sensor.uses_wheels else None, dt)
            if noise is not None:
                if draws is not None:
                    z = draws[k - first]
                    used = k - first + 1
                else:
                    z = rng.standard_normal(3)
                x, y, phi = x + sxy * z[0], y + sxy * z[1], wrap_angle_scalar(phi + sphi * z[2])
            measured = (x, y, phi)
            problem = (None if seen and (x - gx) * (x - gx) + (y - gy) * (y - gy) <= j2 and phi - phi == 0.0
                       else pose_problem(x, y, phi, (gx, gy) if seen else None, j2, motion))  # (its tests inline first)
            if problem is None:
                seen = True
                gx, gy = x, y
                if timed:  # 2. the command
                    t0 = stamp()
                    vx, vy, om = command(k, t, measured, ref)
                    ns(stamp() - t0)
                else:
                    vx, vy, om = command(k, t, measured, ref)
                if ik is None:  # 3. Robot.wheel_speeds_scalar
                    lo = lever * om
                    fl, fr = (vx - vy - lo) * inv_r, (vx + vy + lo) * inv_r
                    rl, rr = (vx + vy - lo) * inv_r, (vx - vy + lo) * inv_r
                    w = (fl, fr, rl, rr) if wmax is None else saturate_wheels(fl, fr, rl, rr, wmax)
                else:
                    w = ik(vx, vy, om)
                fault = 0.0
                ctl_vals = ctl_log()
            elif not hold:
                raise PoseError(pose_error_message(k, x, y, phi, problem), step=k, t=k * dt)
            else:  # hold: nothing computed from a bad pose reaches the wheels
                vx, vy, om, w, fault, ctl_vals = _held(ctl_log, ctl)
            x, y, phi = pose  # 4. the log row of the true pose before acting
            ex, ey = ref[0] - x, ref[1] - y
            eph = ref[2] - phi + _PI  # wrap_angle_scalar (its fmod only outside [0, 2 pi), as the plant's step)
            if not 0.0 <= eph < _TWO_PI:
                eph = fmod(eph, _TWO_PI)
                if eph < 0.0:
                    eph += _TWO_PI
            eph -= _PI
            if eph <= -_PI:
                eph += _TWO_PI
            c, s = cos(phi), sin(phi)
            row = (t, x, y, phi, ref[0], ref[1], ref[2], speeds[k], ref[5], ref[3], ref[4], ex, ey, eph,
                   c * ex + s * ey, -s * ex + c * ey, eph, vx, vy, om, *w, fault, *measured, *ctl_vals, *plant_log())
            if pack is None:
                ext(row)
            else:
                try:
                    pack(buf, off, *row)
                    off += size
                except struct.error:  # a value that is no number, or a row of another width: flat from here on
                    pack, ext = None, flat.spill(off).extend
                    ext(row)
            pose = plant_step(w, dt)  # 5. the plant
            nxt = k + 1
    finally:
        _write_back(sim, nxt, pose, measured, (gx, gy) if seen else None, flat if pack is not None else None, off,
                    (rng, state, used) if draws is not None and used < n else None)
    return flat
