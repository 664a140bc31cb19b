"""The general loop's written-out copies against the functions they copy, bit for bit.

``KinematicPlant.step`` and ``_lagged`` do ``_twist``'s and ``integrate_twist_scalar``'s arithmetic
on locals (docs/decisions.md#general-step-loop); :func:`_reference_step` is the plant's step as it
was written with those calls. ``stack_flat`` packs the log with ``struct`` instead of numpy;
``tracking_errors`` does ``wrap_angle_scalar``'s operations inline.
"""

from __future__ import annotations

import math
import re
import struct

import numpy as np
import pytest

from mecanum.model.geometry import integrate_twist_scalar
from mecanum.model.robot import Robot
from mecanum.plants.kinematic import KinematicPlant
from mecanum.sim.loop import stack_flat


def _bits(values) -> list:
    return [struct.pack("<d", float(v)) for v in values]


def _outcome(f, *args):
    """The bits of what ``f(*args)`` returns, or the type of what it raises."""
    try:
        return _bits(f(*args))
    except ValueError as exc:
        return type(exc)


def _reference_step(plant: KinematicPlant, wheels, dt: float):
    """KinematicPlant.step written with its calls: ``_twist`` and ``integrate_twist_scalar`` per (sub-)step."""
    x, y, phi = plant.pose
    while plant._next_push < len(plant.pushes) and plant.pushes[plant._next_push][0] <= plant.t + 1e-12:
        _, dx, dy = plant.pushes[plant._next_push]
        x, y = x + dx, y + dy
        plant._next_push += 1
    if plant.lag_tau <= 0.0:
        plant._w = tuple(wheels)
        for i in range(4):
            plant._theta[i] += plant._w[i] * dt
        x, y, phi = integrate_twist_scalar(x, y, phi, *plant._twist(plant._w), dt, plant.exact)
    else:
        h = dt / plant.substeps
        a = math.exp(-h / plant.lag_tau)
        w = plant._w
        for _ in range(plant.substeps):
            w_new = tuple(c + (wi - c) * a for wi, c in zip(w, wheels))
            mid = tuple(0.5 * (p + q) for p, q in zip(w, w_new))
            plant._theta = [t + m * h for t, m in zip(plant._theta, mid)]
            x, y, phi = integrate_twist_scalar(x, y, phi, *plant._twist(mid), h, plant.exact)
            w = w_new
        plant._w = w
    plant.t += dt
    plant.pose = (x, y, phi)
    return plant.pose


def _wheel_draws(rng, n: int) -> list:
    """Wheel speeds (rad/s) of every kind the copies branch on: random, a turn under the series' 1e-6,
    no turn (equal wheels), zeros and signed zeros, large turns (the heading wraps), and one at a time."""
    out = []
    for i in range(n):
        kind = i % 6
        if kind == 0:
            w = rng.normal(0.0, 15.0, 4)
        elif kind == 1:
            v = rng.normal(0.0, 10.0)
            e = rng.normal(0.0, 1e-4)
            w = np.array([v - e, v + e, v - e, v + e])  # omega * dt around 1e-6 and below
        elif kind == 2:
            w = np.full(4, rng.normal(0.0, 10.0))
        elif kind == 3:
            w = np.array([0.0, -0.0, 0.0, -0.0]) if rng.random() < 0.5 else np.zeros(4)
        elif kind == 4:
            w = np.array([-1.0, 1.0, -1.0, 1.0]) * rng.uniform(50.0, 400.0)  # spin: the heading wraps
        else:
            w = np.zeros(4)
            w[rng.integers(4)] = rng.normal(0.0, 20.0)
        out.append(tuple(float(v) for v in w))
    return out


@pytest.mark.parametrize("integrator", ["exact", "euler"])
@pytest.mark.parametrize("lag_tau", [0.0, 0.05, 0.3])
@pytest.mark.parametrize("radii", [None, (0.0309, 0.03, 0.0309, 0.03)])
def test_plant_step_is_its_calls_bit_for_bit(integrator, lag_tau, radii):
    rng = np.random.default_rng([len(integrator), int(lag_tau * 100), radii is None])
    pushes = [(0.05, 0.01, -0.02), (0.3, -0.05, 0.0)]
    edges = [-math.pi, math.nextafter(-math.pi, 0), math.nextafter(math.pi, 0), -0.0, math.nan]  # the wrap's edges
    for start in [(0.0, 0.0, 0.0), (1.5, -2.0, math.pi), (0.2, 0.1, -math.pi + 1e-9), (0.0, 0.0, 3.14159),
                  *((0.1, -0.1, e) for e in edges)]:
        fast, slow = (KinematicPlant(Robot(), integrator, radii, lag_tau, pushes) for _ in range(2))
        fast.reset(start)
        slow.reset(start)
        for wheels in _wheel_draws(rng, 120):
            dt = 0.01 if rng.random() < 0.8 else float(rng.uniform(1e-4, 0.05))
            got, want = fast.step(wheels, dt), _reference_step(slow, wheels, dt)
            assert _bits(got) == _bits(want)
            assert _bits(fast.log_values()) == _bits(slow.log_values())
            assert _bits(fast.wheel_angles()) == _bits(slow.wheel_angles())
            assert fast._next_push == slow._next_push and fast.t == slow.t


def test_stack_flat_is_numpys_array_of_the_rows():
    rng = np.random.default_rng(3)
    rows = [tuple(rng.normal(0.0, 10.0 ** rng.integers(-300, 300), 7).tolist()) for _ in range(50)]
    rows.append((0.0, -0.0, math.inf, -math.inf, math.nan, 5e-324, -2.2250738585072014e-308))
    rows.append((1, True, np.float64(0.1), np.float32(0.1), np.float64(-0.0), 2**60, -3))
    flat = [v for r in rows for v in r]
    got, want = stack_flat(flat, len(rows), 7), np.array(rows, dtype=float)
    assert got.shape == want.shape and got.dtype == want.dtype and got.flags.writeable
    assert got.tobytes() == want.tobytes()
    with pytest.raises(ValueError, match="one value per name of their log_columns"):
        stack_flat(flat[:-1], len(rows), 7)


def test_stack_flat_takes_what_numpy_took():
    """None (NaN to numpy) and numeric strings: the old np.array conversion, not a struct error."""
    flat = [1.0, None, "1.5", 2]
    assert stack_flat(flat, 2, 2).tobytes() == np.array([[1.0, None], ["1.5", 2]], dtype=float).tobytes()


class _Uneven:
    """A user's controller whose log rows are short and long in turn (3 columns: 2, then 4 values)."""

    name = "uneven"
    log_columns = ("a", "b", "c")

    def __init__(self, rows=((1.0, 2.0), (1.0, 2.0, 3.0, 4.0))):
        self.rows, self.k = rows, 0

    def reset(self, trajectory, robot):
        self.k = 0

    def command(self, k, t, pose, ref):
        self.k = k
        return ref[3], ref[4], ref[5]

    def log_values(self):
        return self.rows[self.k % len(self.rows)]


def test_a_users_uneven_log_rows_are_an_error_not_shifted_columns():
    """Rows of 2 and 4 values for 3 columns add up to the right total: the flat log alone cannot tell,
    so a user's component is checked at every row (the general loop and Simulation.step)."""
    from mecanum import make_trajectory
    from mecanum.paths import get
    from mecanum.sim.loop import Simulation

    traj = make_trajectory(get("circle"), "paper")
    robot = Robot()
    with pytest.raises(ValueError, match="controller _Uneven's log_values.. gave 2 values for its 3 log_columns"):
        Simulation(traj, _Uneven(), KinematicPlant(robot), robot).run()
    sim = Simulation(traj, _Uneven(((1.0, 2.0, 3.0),)), KinematicPlant(robot), robot)  # right width: logged
    res = sim.run()
    assert res["c"].tolist() == [3.0] * len(res)


def test_tracking_errors_wrap_is_wrap_angle_scalar():
    from mecanum.controllers.reference import tracking_errors
    from mecanum.model.geometry import wrap_angle_scalar

    rng = np.random.default_rng(5)
    pi = math.pi
    edges = [0.0, -0.0, pi, -pi, 2 * pi, -2 * pi, 3 * pi, -3 * pi, math.nextafter(pi, 0), math.nextafter(-pi, 0),
             math.nextafter(pi, 4), math.nextafter(-pi, -4), 1e-300, -1e-300, 1e300, -1e300, math.inf, math.nan]
    phis = edges + rng.normal(0.0, 10.0, 300).tolist() + rng.uniform(-4.0, 4.0, 300).tolist()
    for phi in phis:
        for phd in (edges[:6] + rng.normal(0.0, 4.0, 3).tolist()):
            pose, ref = (0.3, -0.2, phi), (1.0, 2.0, phd, 0.3, 0.0, 0.1)
            if math.isinf(phi):  # fmod's domain error, as wrap_angle_scalar's
                with pytest.raises(ValueError):
                    wrap_angle_scalar(phd - phi)
                with pytest.raises(ValueError):
                    tracking_errors(pose, ref)
                continue
            got = tracking_errors(pose, ref)
            c, s = math.cos(phi), math.sin(phi)
            want = (1.0 - 0.3, 2.0 + 0.2, wrap_angle_scalar(phd - phi), c * (1.0 - 0.3) + s * (2.0 + 0.2),
                    -s * (1.0 - 0.3) + c * (2.0 + 0.2))
            assert _bits(got) == _bits(want)


def test_reference_law_error_gains_is_their_call():
    from mecanum.controllers.reference import ErrorGains, ReferenceController

    class Called(ErrorGains):  # not ErrorGains itself: the law calls it
        pass

    rng = np.random.default_rng(9)
    for a, b in [((1.0, 2.0, 3.0), (0.5, 0.25, 4.0)), tuple(tuple(rng.uniform(0, 5, 3).tolist()) for _ in range(2))]:
        fast, slow = ReferenceController(ErrorGains(a, b)), ReferenceController(Called(a, b))
        for _ in range(500):
            e = rng.normal(0.0, 0.3, 3).tolist()
            ref = (0.0, 0.0, 0.0, *rng.normal(0.0, 0.5, 3).tolist())
            if rng.random() < 0.2:
                e[rng.integers(3)] = [0.0, -0.0, math.nan, math.inf][rng.integers(4)]
            assert _outcome(fast.law, 1.0, *e, ref) == _outcome(slow.law, 1.0, *e, ref)


class _Odd:
    """A user's controller logging 2 columns whose row at step ``at`` is ``row`` (else two floats)."""

    name = "odd"
    log_columns = ("a", "b")

    def __init__(self, at: int, row):
        self.at, self.row, self.k = at, row, 0

    def reset(self, trajectory, robot):
        self.k = 0

    def command(self, k, t, pose, ref):
        self.k = k
        return ref[3], ref[4], ref[5]

    def log_values(self):
        return self.row if self.k == self.at else (float(self.k), -0.0)


def _stepped(sim) -> list:
    """The flat log of ``sim`` run by ``Simulation.step``, step after step (the rows as step() gives them)."""
    sim.reset(0)
    flat = []
    while not sim.done:
        flat.extend(sim.step()[0])
    return flat


@pytest.mark.parametrize("at", [0, 5, 256, 700])
@pytest.mark.parametrize("row", [(None, 1.0), ("1.5", 2), (np.float32(0.1), 2**70), (1.0,), ()])
def test_run_packs_its_rows_as_stack_flat_of_the_steps(at, row):
    """Simulation.run packs each row as it is made (RowLog); a row struct refuses (None, a str, another width)
    turns the log into the flat list from there on: the array (or the error) is stack_flat's of step()'s rows."""
    from mecanum import make_trajectory
    from mecanum.paths import get
    from mecanum.sim.loop import Simulation

    traj = make_trajectory(get("circle"), "paper", dt=0.025)  # 841 steps: four blocks of the run's loop
    robot = Robot()
    sim = Simulation(traj, _Odd(at, row), KinematicPlant(robot, lag_tau=0.05), robot, noise=(0.01, 0.02))
    n, width = len(traj.references()) - 1, len(sim.controller.log_columns) + 32
    assert n > 700
    try:
        want = stack_flat(_stepped(sim), n, width)
    except ValueError as exc:
        with pytest.raises(ValueError, match=re.escape(str(exc))):
            sim.run(0)
        return
    got = sim.run(0)
    assert got.data.tobytes() == want.tobytes() and got.data.shape == (n, width)


def test_robot_lever_computed_once_is_the_formula():
    """``Robot.lever`` is cached on the (frozen) Robot: the same value, and equality, hashing, pickling and
    ``dataclasses.replace`` are as for a Robot without it."""
    import dataclasses
    import pickle

    a, b = Robot(), Robot()
    assert _bits([a.lever]) == _bits([0.5 * (a.wheelbase + a.track)])
    assert a == b and hash(a) == hash(b) and pickle.loads(pickle.dumps(a)) == b
    c = dataclasses.replace(a, track=0.5)
    assert _bits([c.lever]) == _bits([0.5 * (0.316 + 0.5)]) and c != a
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.lever = 1.0


def test_the_runs_generator_is_as_before():
    """``Simulation.rng`` is made when first used (default_rng(0) before any reset), and a truth sensor's reset
    counts its spawn without making the child generator it would not use: later spawns get the same seeds."""
    from mecanum import make_trajectory
    from mecanum.paths import get
    from mecanum.sensors.truth import TruthSensor
    from mecanum.sim.loop import Simulation

    traj = make_trajectory(get("circle"), "paper")
    robot = Robot()
    fresh = Simulation(traj, _Odd(-1, ()), KinematicPlant(robot), robot, sensor=TruthSensor())
    assert fresh.rng.bit_generator.state == np.random.default_rng(0).bit_generator.state
    sim = Simulation(traj, _Odd(-1, ()), KinematicPlant(robot), robot, noise=(0.01, 0.0), sensor=TruthSensor())
    sim.run(7)
    want = np.random.default_rng(7)
    want.spawn(1)  # the sensor's, at reset
    want.standard_normal((len(traj.references()) - 1, 3))  # the noise
    assert sim.rng.bit_generator.state == want.bit_generator.state
    assert sim.rng.spawn(2)[1].random(3).tolist() == want.spawn(2)[1].random(3).tolist()


class _Headings:
    """A user's plant that puts the robot at the headings given, one a step (x, y fixed)."""

    log_columns = ()

    def __init__(self, phis):
        self.phis, self.k = phis, 0

    def reset(self, pose, rng=None):
        self.k = 0
        return (0.0, 0.0, self.phis[0])

    def step(self, wheels, dt):
        self.k += 1
        return (0.0, 0.0, self.phis[self.k % len(self.phis)])

    def log_values(self):
        return ()


def test_the_logs_heading_error_is_wrap_angle_scalar():
    """advance's log wraps phi_d - phi inline, with fmod only outside [0, 2 pi): wrap_angle_scalar's doubles."""
    from mecanum import make_trajectory
    from mecanum.model.geometry import wrap_angle_scalar
    from mecanum.paths import get
    from mecanum.sim.loop import Simulation

    traj = make_trajectory(get("circle"), "paper")
    refs = traj.references()
    rng = np.random.default_rng(11)
    pi = math.pi
    phis = []
    for phd in (r[2] for r in refs[:-1]):  # headings that put phi_d - phi + pi at 0, 2 pi and either side of them
        for off in (pi, -pi, math.nextafter(pi, 0), math.nextafter(-pi, 0), math.nextafter(pi, 4), 0.0, -0.0, 1e-300):
            phis.append(phd + off)
    phis = phis[:150] + rng.normal(0.0, 10.0, 50).tolist() + [math.nan] + phis[150:]
    robot = Robot()
    res = Simulation(traj, _Odd(-1, ()), _Headings(phis), robot, on_bad_pose="hold", max_pose_jump=1e6).run(0)
    want = [wrap_angle_scalar(r[2] - p) for r, p in zip(refs, res["phi"].tolist())]
    assert _bits(res["ephi"]) == _bits(want) and _bits(res["ephir"]) == _bits(want)
