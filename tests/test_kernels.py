"""Each batch kernel against its scalar twin (seeded random inputs; exact where the arithmetic is
the same operations, else 1e-12 for numpy's sin/cos/exp against Python's math)."""

import math

import numpy as np
import pytest

from mecanum.config import config_from_dict
from mecanum.controllers.neural import NeuralController, divergence_message
from mecanum.controllers.reference import (ConstantGains, ErrorGains, ReferenceController, SpeedGains, law_rows,
                                           robot_frame_errors_rows, schedule_rows, tracking_errors)
from mecanum.model.geometry import (integrate_twist_rows, integrate_twist_scalar, wrap_angle_like_scalar,
                                    wrap_angle_scalar)
from mecanum.model.network import BatchNetwork, FastNetwork, NumpyNetwork, ParamLayout, exp_libm, param_names
from mecanum.model.robot import Robot
from mecanum.plants.kinematic import KinematicPlant, kinematic_step_rows
from mecanum.sim.build import build_trajectory
from mecanum.sim.loop import (BASE_COLUMNS, BatchMeasurement, PoseError, Simulation, STATUS, failure_status,
                              step_motion)

B = 64


@pytest.fixture
def rng():
    return np.random.default_rng(20240611)


@pytest.mark.parametrize("mws", [None, 40.0])
def test_wheel_speeds_rows_equals_scalar(rng, mws):
    robot = Robot(max_wheel_speed=mws)
    tw = rng.normal(0.0, 1.0, (3, B))
    W, aw, peak = robot.wheel_speeds_rows(*tw)
    for i in range(B):
        w = robot.wheel_speeds_scalar(*tw[:, i].tolist())
        assert tuple(W[:, i].tolist()) == w
        assert peak[i] == max(abs(v) for v in w)
    assert np.array_equal(aw, np.abs(W))


def test_wrap_angle_like_scalar_equals_scalar(rng):
    a = np.concatenate([rng.uniform(-20, 20, B), [math.pi, -math.pi, 0.0, 3 * math.pi, -7.0, 1e-300]])
    assert wrap_angle_like_scalar(a).tolist() == [wrap_angle_scalar(v) for v in a.tolist()]


@pytest.mark.parametrize("exact", [True, False])
def test_integrate_twist_rows_matches_scalar(rng, exact):
    pose = rng.normal(0.0, 2.0, (3, B))
    tw = rng.normal(0.0, 1.0, (3, B))
    tw[2, : B // 4] = rng.normal(0.0, 1e-6, B // 4)  # the series branch near omega = 0
    dt = 0.02
    got = np.array(integrate_twist_rows(*pose, *tw, dt, exact))
    for i in range(B):
        want = integrate_twist_scalar(*pose[:, i].tolist(), *tw[:, i].tolist(), dt, exact)
        assert got[:, i] == pytest.approx(want, abs=1e-12, rel=1e-12)
    if not exact:  # no transcendental function but cos/sin of the heading: pass the scalar's in
        c, s = np.array([math.cos(v) for v in pose[2]]), np.array([math.sin(v) for v in pose[2]])
        got = integrate_twist_rows(*pose, *tw, dt, exact, c, s)
        for i in range(B):
            want = integrate_twist_scalar(*pose[:, i].tolist(), *tw[:, i].tolist(), dt, exact)
            assert (got[0][i], got[1][i], got[2][i]) == want


def _schedules(kind, rng):
    a = rng.uniform(0.5, 3.0, (3, B))
    b = rng.uniform(0.0, 5.0, (3, B))
    cv, cw = rng.uniform(0, 2, B), rng.uniform(0, 2, B)
    rows = schedule_rows(kind, a, b, cv, cw)
    scalar = [{"constant": lambda i: ConstantGains(tuple(a[:, i].tolist())),
               "error": lambda i: ErrorGains(tuple(a[:, i].tolist()), tuple(b[:, i].tolist())),
               "speed": lambda i: SpeedGains(tuple(a[:, i].tolist()), float(cv[i]), float(cw[i]))}[kind](i)
              for i in range(B)]
    return rows, scalar


@pytest.mark.parametrize("vyd", [0.0, 0.25])
@pytest.mark.parametrize("kind", ["constant", "error", "speed"])
def test_law_rows_matches_reference_law(rng, kind, vyd):
    rows, scalar = _schedules(kind, rng)
    pose = rng.normal(0.0, 0.3, (3, B))
    ref = (0.4, -0.2, 0.7, 0.35, vyd, -0.6)
    E = np.array([ref[0] - pose[0], ref[1] - pose[1], [wrap_angle_scalar(ref[2] - v) for v in pose[2]]])
    c = np.array([math.cos(v) for v in pose[2]])
    s = np.array([math.sin(v) for v in pose[2]])
    er = robot_frame_errors_rows(c, s, *E)
    vx, vy, om = law_rows(rows, er, ref[3], ref[4], ref[5])
    for i in range(B):
        _, _, eph, exr, eyr = tracking_errors(tuple(pose[:, i].tolist()), ref)
        assert (er[0, i], er[1, i], er[2, i]) == (exr, eyr, eph)  # the same operations: exact
        want = ReferenceController(scalar[i]).law(0.0, exr, eyr, eph, ref)
        assert (vx[i], vy[i], om[i]) == pytest.approx(want, abs=1e-12, rel=1e-12)


def test_param_layout():
    for h in (1, 3, 5):
        lay = ParamLayout(h)
        assert lay.size == 7 * h + 3 == len(lay.names) and lay.names == param_names(h)
        p = np.arange(lay.size, dtype=float)
        net = NumpyNetwork(h, p)
        W1, b1, W2, b2 = lay.split(p)
        assert np.array_equal(W1, net.W1) and np.array_equal(b1, net.b1)
        assert np.array_equal(W2, net.W2) and np.array_equal(b2, net.b2)
        assert np.array_equal(net.params, p)
        assert [lay.names[i] for i in range(lay.b2.start, lay.size)] == ["b2_0", "b2_1", "b2_2"]


@pytest.mark.parametrize("hidden", [3, 5])
def test_batch_network_train_step_equals_fast_network(rng, hidden):
    lay = ParamLayout(hidden)
    P0 = rng.normal(0.0, 0.5, (B, lay.size))
    al = rng.uniform(0.1, 2.0, B)
    bnet = BatchNetwork(hidden, P0, al, np.full(B, 1e3), np.full(B, 10.0), exp_libm)
    nets = [FastNetwork(hidden, P0[i], al[i]) for i in range(B)]
    for _ in range(5):
        XI = rng.normal(0.0, 0.5, (3, B))
        R = rng.normal(0.0, 0.5, (3, B))
        u, s, cost = bnet.train_step(XI, R)
        for i, net in enumerate(nets):
            un, c = net.train_step(*XI[:, i].tolist(), *R[:, i].tolist())
            assert tuple(u[:, i].tolist()) == un and cost[i] == c
            assert tuple(s[:, i].tolist()) == tuple(a - b for a, b in zip(un, R[:, i].tolist()))
            assert bnet.P[:, i].tolist() == net.params
    fwd = bnet.forward(XI)
    for i, net in enumerate(nets):
        assert tuple(fwd[:, i].tolist()) == net.forward(*XI[:, i].tolist())


def test_batch_network_guard_matches_neural_controller(rng):
    h = 3
    lay = ParamLayout(h)
    P0 = rng.normal(0.0, 1.0, (B, lay.size))
    P0[: B // 8, 0] = 30.0  # some weights beyond the bound after the update
    wb, ob = rng.uniform(5.0, 50.0, B), rng.uniform(0.5, 3.0, B)
    bnet = BatchNetwork(h, P0, np.full(B, 1.0), wb, ob)
    XI = rng.normal(0.0, 1.0, (3, B))
    u, _, _ = bnet.train_step(XI, rng.normal(0.0, 1.0, (3, B)))
    ok, umax = bnet.check(u)
    assert ok is not None and not ok.all() and ok.any()
    for i in range(B):
        ctl = NeuralController(h, 1.0, None, weight_bound=float(wb[i]), output_bound=float(ob[i]))
        assert bool(ok[i]) == ctl._ok(tuple(u[:, i].tolist()), bnet.P[:, i].tolist())
    quiet = BatchNetwork(h, np.zeros((B, lay.size)), np.full(B, 0.1), wb, ob)
    u, _, _ = quiet.train_step(XI * 0.01, np.zeros((3, B)))
    assert quiet.check(u) == (None, None)  # the fast path: everyone within the smallest bounds


def test_divergence_message_is_the_single_loops():
    msg = divergence_message(12, 0.24, True, 10.0, 1e3)
    assert msg == ("network diverged at step 12 (t = 0.24 s): its output u_n is non-finite or beyond "
                   "network.output_bound = 10; lower network.learning_rate or the controller gains, or set "
                   "network.guard = \"fallback\"")
    assert "a weight is non-finite or beyond network.weight_bound = 1000;" in divergence_message(1, 0, False, 10, 1e3)


@pytest.mark.parametrize("exact", [True, False])
def test_kinematic_step_rows_matches_plant(rng, exact):
    robot = Robot()
    radii = rng.uniform(0.027, 0.033, (4, B))
    pose = rng.normal(0.0, 1.0, (3, B))
    W = rng.normal(0.0, 20.0, (4, B))
    got = kinematic_step_rows(*pose, W, radii, robot.lever, 0.02, exact)
    for i in range(B):
        plant = KinematicPlant(robot, "exact" if exact else "euler", radii[:, i].tolist())
        plant.reset(pose[:, i].tolist())
        want = plant.step(tuple(W[:, i].tolist()), 0.02)
        assert (got[0][i], got[1][i], got[2][i]) == pytest.approx(want, abs=1e-12, rel=1e-12)


class _Still:
    name, log_columns = "still", ()

    def reset(self, trajectory=None, robot=None):
        pass

    def command(self, k, t, pose, ref):
        return 0.0, 0.0, 0.0

    def log_values(self):
        return ()


def test_batch_measurement_matches_simulation_measure(rng):
    traj = build_trajectory(config_from_dict({"trajectory": {"path": "circle"}}))
    noise = np.column_stack([rng.uniform(0.0, 0.05, B), rng.uniform(0.0, 0.05, B)])
    noise[::5] = 0.0  # some rollouts without noise
    seeds = np.arange(B) + 7
    jump = np.full(B, 0.5)
    meas = BatchMeasurement(noise, seeds, 3, jump, step_motion(traj))  # the same allowance as the single loop
    sims = [Simulation(traj, _Still(), KinematicPlant(), Robot(), noise=tuple(noise[i].tolist()) if noise[i].any()
                       else None, max_pose_jump=0.5) for i in range(B)]
    for i, sim in enumerate(sims):
        sim.reset(int(seeds[i]))
    pose = rng.normal(0.0, 1.0, (3, B))
    alive = np.ones(B, dtype=bool)
    for k in range(3):
        if k == 2:
            pose[0, 3] += 2.0  # a jump
            pose[1, 4] = np.nan  # a non-finite pose
        mp = meas.measure(k, *pose)
        bad, msgs = meas.check(k, *mp, alive)
        for i, sim in enumerate(sims):
            sim.pose, sim.k = tuple(pose[:, i].tolist()), k
            try:
                m = sim.step()[0][BASE_COLUMNS.index("x_meas"):BASE_COLUMNS.index("phi_meas") + 1]
                assert i not in msgs and tuple(v[i] for v in mp) == m
            except PoseError as exc:
                assert msgs[i] == str(exc) and bad[i]
    assert sorted(msgs) == [3, 4] and "jumped" in msgs[3] and "is not finite" in msgs[4]


def test_one_status_vocabulary():
    from mecanum.controllers.base import DivergenceError
    from mecanum.plants.base import PlantError
    from mecanum.sim.batch.result import STATUS as BATCH_STATUS

    assert STATUS == BATCH_STATUS == ("ok", "diverged", "pose_error", "plant_error")
    assert [failure_status(e) for e in (DivergenceError("x"), PoseError("x"), PlantError("x"))] == list(STATUS[1:])


def test_a_block_that_stops_leaves_the_noise_generator_as_step_by_step():
    """Simulation.run draws a block's noise at once (stepper._predraw); when a step raises, the generator
    is left as if every step had drawn its own: the failing step's draw included."""
    from mecanum import KinematicPlant, PoseError, ReferenceController, Robot, Simulation
    from mecanum.config import config_from_dict
    from mecanum.sim.build import build_trajectory

    traj = build_trajectory(config_from_dict({"trajectory": {"path": "circle"}}))

    def sim():
        return Simulation(traj, ReferenceController(), KinematicPlant(), Robot(), noise=(0.02, 0.0),
                          max_pose_jump=0.0, fused=False)
    a = sim()
    with pytest.raises(PoseError) as one:
        a.run(seed=5)
    b = sim()
    b.reset(5)
    with pytest.raises(PoseError) as other:
        while True:
            b.step()  # one step at a time: each draws its own noise
    assert one.value.step == other.value.step >= 1  # inside a pre-drawn block (it starts at step 0)
    assert a.rng.bit_generator.state == b.rng.bit_generator.state
