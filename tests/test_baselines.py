"""The baseline controllers: convergence, MPC wheel limits, configuration, and each law's details."""

import math
import sys

import numpy as np
import pytest

from mecanum.config import ConfigError

from mecanum.sim.build import config_from_dict
from mecanum.controllers import HolonomicController, MPCController, TVPIDController, create, names
from mecanum.sim.build import build_controller
from mecanum.paths import get
from mecanum.paths.heading import Tangent
from mecanum.plants.kinematic import KinematicPlant
from mecanum.model.robot import Robot
from mecanum.sim.loop import Simulation
from mecanum.paths.trajectory import make_trajectory

FEEDBACK = ["reference", "nn", "nn_random", "nn_learn_first", "pid", "holonomic", "mpc"]
OFFSET = (0.2, -0.15, math.radians(15.0))


def _needs(name):
    if name == "mpc":
        pytest.importorskip("osqp", reason="the MPC needs the 'mpc' extra (osqp)")


@pytest.fixture(scope="module")
def circle():
    return make_trajectory(get("circle"), "paper", 0.3, 0.1)


def _run(traj, ctrl, robot=None, start=None, seed=0):
    robot = robot or Robot()
    if start is None:
        start = (traj.x[0] + OFFSET[0], traj.y[0] + OFFSET[1], traj.phi[0] + OFFSET[2])
    return Simulation(traj, ctrl, KinematicPlant(robot), robot, start).run(seed)


def _cmd_wheels(res, robot):
    q = np.column_stack([res["vx_cmd"], res["vy_cmd"], res["omega_cmd"]])
    return q @ robot.jacobian().T


def test_every_baseline_is_registered():
    assert set(FEEDBACK) | {"feedforward"} <= set(names())


@pytest.mark.parametrize("name", FEEDBACK)
def test_converges_from_offset_on_circle(circle, name):
    _needs(name)
    res = _run(circle, create(name, config_from_dict({})))
    pos = np.hypot(res["ex"], res["ey"])
    half = len(pos) // 2
    assert pos[0] == pytest.approx(0.25, abs=1e-9)  # the offset really is applied
    assert pos[half:].max() < 5e-3, f"{name}: max position error over the second half {pos[half:].max():.4f} m"
    assert pos[-1] < 1e-3
    assert np.abs(res["ephi"][half:]).max() < math.radians(0.5)


def test_feedforward_alone_does_not_converge(circle):
    """The convergence test above can fail: without feedback the offset stays."""
    res = _run(circle, create("feedforward", config_from_dict({})))
    assert np.hypot(res["ex"], res["ey"])[-1] > 0.1


# --- the MPC ------------------------------------------------------------------------------
@pytest.fixture
def osqp():
    return pytest.importorskip("osqp", reason="the MPC needs the 'mpc' extra (osqp)")


@pytest.mark.parametrize("where", ["robot", "mpc"])
def test_mpc_respects_wheel_speed_limit_every_step(osqp, where):
    """A faster circle needs ~17 rad/s; the limit is 12 rad/s; the QP (not just the final scaling) obeys it."""
    traj = make_trajectory(get("circle"), "paper", 0.5, 0.1)
    limit = 12.0
    fields = {"robot": {"max_wheel_speed": limit}} if where == "robot" else {"mpc": {"max_wheel_speed": limit}}
    cfg = config_from_dict(fields)
    robot = Robot(max_wheel_speed=limit if where == "robot" else None)
    demand = np.abs(np.column_stack([traj.v, 0 * traj.v, traj.omega]) @ robot.jacobian().T).max()
    assert demand > limit * 1.3  # the path asks for more than the limit
    res = _run(traj, build_controller(cfg, "mpc"), robot)
    w = np.abs(_cmd_wheels(res, robot)).max(axis=1)
    assert np.all(w <= limit * (1 + 1e-9)), f"step {int(np.argmax(w))}: {w.max():.4f} rad/s > {limit}"
    assert np.all(res["qp_peak_wheel"] <= limit * 1.01)  # the QP solution itself, before the final scaling
    assert np.mean(w > limit * 0.98) > 0.5  # and the limit is actually active most of the run
    assert res["qp_fallback"].sum() == 0


def test_mpc_qp_built_once_per_run_and_reproducible(osqp, circle):
    ctrl = create("mpc", config_from_dict({}))
    r1 = _run(circle, ctrl)
    assert ctrl.builds == 1  # set up in reset; the 210 steps only updated it in place
    r2 = _run(circle, ctrl)
    assert ctrl.builds == 2
    assert np.array_equal(r1.data, r2.data)  # nothing of the first run is left in the solver
    assert np.array_equal(r1.data, _run(circle, create("mpc", config_from_dict({}))).data)


def test_mpc_fast_path_matches_public_api(osqp, circle):
    a = create("mpc", config_from_dict({}))
    b = create("mpc", config_from_dict({}))
    b.fast = False
    ra, rb = _run(circle, a), _run(circle, b)
    cols = ["vx_cmd", "vy_cmd", "omega_cmd"]
    assert np.allclose(np.column_stack([ra[c] for c in cols]), np.column_stack([rb[c] for c in cols]), atol=1e-9)


def test_mpc_extension_setup_is_the_wrappers(osqp, circle, monkeypatch):
    """The fast path sets OSQP's extension solver up itself (the wrapper's setup costs ~0.8 ms a run);
    set up through ``osqp.OSQP().setup`` instead, the same settings and the same run, bit for bit."""
    from mecanum.controllers import mpc

    a = create("mpc", config_from_dict({}))
    ra = _run(circle, a)
    assert a.prob is a._raw is not None  # no wrapper object in the fast path

    wrappers = []

    def via_wrapper(osqp_mod, key, P, A, settings):
        p = osqp_mod.OSQP()
        p.setup(P.copy(), np.zeros(P.shape[0]), A.copy(), -np.ones(A.shape[0]), np.ones(A.shape[0]), **settings)
        wrappers.append(p)
        return p._solver

    monkeypatch.setattr(mpc, "_extension_solver", via_wrapper)
    rb = _run(circle, create("mpc", config_from_dict({})))
    assert ra.data.tobytes() == rb.data.tobytes()
    ours, theirs = mpc._extension_settings(wrappers[0].ext, a._settings()), wrappers[0].settings
    fields = [f for f in dir(theirs) if not f.startswith("_")]
    assert len(fields) > 20 and all(getattr(ours, f) == getattr(theirs, f) for f in fields)


def test_mpc_zero_error_gives_feedforward(osqp, circle):
    ctrl = create("mpc", config_from_dict({}))
    ctrl.reset(circle, Robot())
    ref = circle.references()[5]
    vx, vy, om = ctrl.command(5, 0.5, ref[:3], ref)
    assert (vx, vy, om) == pytest.approx((ref[3], ref[4], ref[5]), abs=1e-4)


def test_mpc_horizon_and_warm_start_options(osqp, circle):
    for fields in ({"mpc": {"horizon": 1}}, {"mpc": {"horizon": 25, "warm_start": False}}):
        res = _run(circle, build_controller(config_from_dict(fields), "mpc"))
        assert np.hypot(res["ex"], res["ey"])[-1] < 1e-3, fields


def test_mpc_without_osqp_is_a_config_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "osqp", None)  # makes `import osqp` raise ImportError
    with pytest.raises(ConfigError, match=r"controller\.type: 'mpc' needs the OSQP solver.*mecanum\[mpc\]"):
        create("mpc", config_from_dict({}))


# --- configuration -------------------------------------------------------------------------
@pytest.mark.parametrize("fields, message", [
    ({"mpc": {"horizon": 0}}, r"^mpc\.horizon: must be in \[1, 200\] steps \(got 0\)"),
    ({"mpc": {"horizon": 2.5}}, r"^mpc\.horizon: must be an integer"),
    ({"mpc": {"r": [0.1, 0.0, 0.1]}}, r"^mpc\.r\[1\]: must be in \(0, "),
    ({"mpc": {"max_wheel_speed": -1}}, r"^mpc\.max_wheel_speed: must be in \(0, "),
    ({"pid": {"kp": [1.0, -1.0, 1.0]}}, r"^pid\.kp\[1\]: must be in \(0, "),
    ({"pid": {"schedule": "time"}}, r"^pid\.schedule: must be one of constant, error"),
    ({"pid": {"integral_limit": [0.1, 0.1]}}, r"^pid\.integral_limit: must be a list of 3 numbers"),
    ({"holonomic": {"kp_xy": "fast"}}, r"^holonomic\.kp_xy: must be a number"),
    ({"holonomic": {"feedforward": 1}}, r"^holonomic\.feedforward: must be true or false"),
    ({"holonomic": {"kp_x": 1.0}}, r"^holonomic\.kp_x: unknown key; did you mean 'kp_xy'"),
])
def test_config_errors_name_the_field(fields, message):
    with pytest.raises(ConfigError, match=message):
        config_from_dict(fields)


@pytest.mark.parametrize("build, message", [
    (lambda: TVPIDController(kp=(1.0, -1.0, 1.0)), r"^pid\.kp\[1\]: must be in \(0, "),
    (lambda: TVPIDController(schedule="speed"), r"^pid\.schedule: must be one of"),
    (lambda: HolonomicController(kp_xy=float("nan")), r"^holonomic\.kp_xy: must be in"),
    (lambda: MPCController(horizon=0), r"^mpc\.horizon: must be in \[1, 200\]"),
    (lambda: MPCController(r=(0.1, 0.1)), r"^mpc\.r: must be a list of 3 numbers"),
    (lambda: MPCController(q=1.0), r"^mpc\.q: must be a list of 3 numbers"),
    (lambda: TVPIDController(ki=np.array([1.0, 1.0, -1.0])), r"^pid\.ki\[2\]: must be in \[0, "),
])
def test_api_arguments_checked_like_config(build, message):
    with pytest.raises(ConfigError, match=message):
        build()


def test_controllers_take_their_sections():
    cfg = config_from_dict({"pid": {"kp": [1.0, 2.0, 3.0], "schedule": "constant"},
                            "holonomic": {"kp_xy": 4.0, "kp_heading": 5.0},
                            "network": {"learning_rate": 0.5, "seed": 7}})
    pid = build_controller(cfg, "pid")
    assert pid.kp == (1.0, 2.0, 3.0) and pid.kp_slope == (0.0, 0.0, 0.0)
    hol = build_controller(cfg, "holonomic")
    assert hol.gxy[0] == 4.0 and hol.gth[0] == 5.0
    rnd, first = build_controller(cfg, "nn_random"), build_controller(cfg, "nn_learn_first")
    assert rnd.net.learning_rate == first.net.learning_rate == 0.5  # other [network] fields kept
    assert rnd.name == "nn_random" and first.name == "nn_learn_first"
    assert first.learn_first and not rnd.learn_first
    assert all(v == 0.0 for v in first.initial) and any(v != 0.0 for v in rnd.initial)
    again = build_controller(cfg, "nn_random")
    other = build_controller(config_from_dict({"network": {"seed": 8}}), "nn_random")
    assert again.initial == rnd.initial != other.initial  # seeded


# --- the PID and the holonomic law in detail ----------------------------------------------
def test_pid_gain_schedule_and_linear_decoupling():
    pid = TVPIDController(kp=(1.0, 2.0, 3.0), kp_slope=(10.0, 10.0, 10.0), kp_max=2.5, ki=(0, 0, 0),
                          kd=(0, 0, 0), derivative_tau=0.0)
    pid.reset(None, None)
    ref = (0.0, 0.0, 0.0, 0.3, 0.0, 0.4)
    vx, vy, om = pid.command(0, 0.0, (-0.05, 0.0, 0.0), ref)  # e_xR = 0.05 only
    k = pid.log_values()[:3]
    assert k == pytest.approx((1.5, 2.0, 2.5))  # 1 + 10*0.05; 2 + 0; min(3 + 0, 2.5)
    # q = q_dR + A e + K_p e with A e = [Omega_d e_y, -Omega_d e_x + V_d e_phi, 0]
    assert (vx, vy, om) == pytest.approx((0.3 + 1.5 * 0.05, -0.4 * 0.05, 0.4))


def test_pid_integral_clamped_and_conditional_under_saturation(circle):
    robot = Robot(max_wheel_speed=20.0)
    cfg = config_from_dict({"pid": {"i_zone": [10.0, 10.0, 10.0]}})  # no integral separation here
    start = (circle.x[0] + 0.5, circle.y[0] - 0.4, circle.phi[0] + 0.5)
    res = _run(circle, create("pid", cfg), robot, start=start)
    lim = cfg.pid.integral_limit
    ints = np.column_stack([res["int_ex"], res["int_ey"], res["int_ephi"]])
    assert np.all(np.abs(ints) <= np.asarray(lim) + 1e-12)
    assert (res["antiwindup"] == 1).sum() > 0  # the large offset saturates the wheels at first
    prev = np.vstack([np.zeros(3), ints[:-1]])
    sat = np.abs(_cmd_wheels(res, robot)).max(axis=1) > 20.0
    assert sat.sum() > 0 and np.all(np.abs(ints[sat]) <= np.abs(prev[sat]) + 1e-12)  # held while saturated
    assert np.hypot(res["ex"], res["ey"])[-1] < 2e-3


def test_pid_integral_zone(circle):
    cfg = config_from_dict({})
    res = _run(circle, create("pid", cfg), start=(circle.x[0] + 0.5, circle.y[0] - 0.4, circle.phi[0] + 0.5))
    errs = np.column_stack([res["exr"], res["eyr"], res["ephir"]])
    ints = np.column_stack([res["int_ex"], res["int_ey"], res["int_ephi"]])
    outside = np.abs(errs) >= np.asarray(cfg.pid.i_zone)
    assert outside.any() and (~outside).any()
    assert np.all(ints[outside] == 0.0) and np.any(ints[~outside] != 0.0)


def test_holonomic_rotates_world_feedback_into_robot_frame():
    hol = HolonomicController(kp_xy=2.0, kp_heading=1.0)
    hol.reset(None, None)
    ref = (1.0, 0.0, 0.0, 0.3, 0.0, 0.1)
    # on the reference: pure feed-forward
    assert hol.command(0, 0.0, (1.0, 0.0, 0.0), ref) == pytest.approx((0.3, 0.0, 0.1))
    # robot heading +90 deg, 0.1 m behind in world x, heading error -90 deg
    hol.reset(None, None)
    vx, vy, om = hol.command(0, 0.0, (0.9, 0.0, math.pi / 2), ref)
    vxw = 0.3 + 2.0 * 0.1  # world x velocity; robot frame: x_R = world +y... so it is -y_R
    assert (vx, vy, om) == pytest.approx((0.0, -vxw, 0.1 + 1.0 * (-math.pi / 2)))


def test_mpc_solver_stopping_short_falls_back_within_limits(osqp, circle):
    cfg = config_from_dict({"mpc": {"max_iter": 1, "eps_abs": 1e-9, "eps_rel": 1e-9, "max_wheel_speed": 15.0}})
    res = _run(circle, build_controller(cfg, "mpc"))
    assert res["qp_fallback"].sum() == len(res)  # never solved: the previous plan (or u = 0) every step
    assert np.all(np.isfinite(res.data))
    assert np.all(np.abs(_cmd_wheels(res, Robot())) <= 15.0 * (1 + 1e-9))


def test_mpc_peak_by_the_mecanum_pattern_is_the_general_one(osqp, monkeypatch):
    """The wheel peak from J's pattern (three products instead of twelve) gives the run of the general
    expression bit for bit: the log (qp_peak_wheel) and the commands, with the limit scaling them often."""
    from mecanum.controllers import mpc

    traj = make_trajectory(get("circle"), "paper", 0.5, 0.1)
    robot = Robot(max_wheel_speed=12.0)
    lateral = make_trajectory(get("figure_eight"), "paper", 0.4, 0.1, heading=Tangent(math.pi / 2))  # vy_d != 0
    for tr in (traj, lateral):
        a = create("mpc", config_from_dict({}))
        ra = _run(tr, a, robot)
        assert a._jab is not None and a._has_ax
        with monkeypatch.context() as m:
            m.setattr(mpc, "_mecanum_pattern", lambda jf: None)
            b = create("mpc", config_from_dict({}))
            rb = _run(tr, b, robot)
            assert b._jab is None
        assert ra.data.tobytes() == rb.data.tobytes()
    assert mpc._mecanum_pattern(tuple(Robot(wheel_radius=0.031, wheelbase=0.3, track=0.25).jacobian().ravel().tolist())) is not None
    jf = list(robot.jacobian().ravel().tolist())
    jf[7] = math.nextafter(jf[7], 0.0)
    assert mpc._mecanum_pattern(tuple(jf)) is None


def test_mpc_tracking_errors_written_out_are_tracking_errors(osqp, circle):
    """The command's errors (tracking_errors) set the initial-state rows of l and u to the values
    tracking_errors gives, wrap edges and signed zeros included."""
    import struct

    from mecanum.controllers.reference import tracking_errors

    ctl = create("mpc", config_from_dict({}))
    ctl.reset(circle, Robot())
    refs = circle.references()
    rng = np.random.default_rng(3)
    pi = math.pi
    edges = [0.0, -0.0, pi, -pi, 3 * pi, math.nextafter(pi, 0), math.nextafter(-pi, 0), 1e-300, -7.0]
    for i in range(120):
        k = int(rng.integers(0, len(refs)))
        ref = refs[k]
        phi = edges[i] if i < len(edges) else float(ref[2] + rng.normal(0.0, 3.0))
        pose = (ref[0] + float(rng.normal(0.0, 0.05)), ref[1] - float(rng.normal(0.0, 0.05)), phi)
        ctl.command(k, k * circle.dt, pose, ref)
        _, _, e2, e0, e1 = tracking_errors(pose, ref)
        dv, dvy, dw = ctl._dv_k[k], ctl._dvy_k[k], ctl._dw_k[k]
        b0 = e0 + dw * e1
        if dvy != 0.0:
            b0 -= dvy * e2
        want = struct.pack("3d", b0, e1 - dw * e0 + dv * e2, e2)
        assert struct.pack("3d", *ctl._lo_rows[k][:3].tolist()) == want == struct.pack("3d", *ctl._hi_rows[k][:3])


def test_mpc_reference_rows_kept_across_runs(osqp, circle):
    """A second run of the same trajectory, robot and limit takes the rows kept from the first (its own copies
    of l and u): the same run bit for bit as from fresh rows; a trajectory with other speeds gets its own."""
    from mecanum.controllers import mpc

    mpc._ROWS.clear()
    first = _run(circle, create("mpc", config_from_dict({})))
    assert len(mpc._ROWS) == 1
    ctl = create("mpc", config_from_dict({}))
    again = _run(circle, ctl)
    assert len(mpc._ROWS) == 1 and not np.shares_memory(ctl._lo_rows, next(iter(mpc._ROWS.values()))[1])
    assert first.data.tobytes() == again.data.tobytes()
    faster = make_trajectory(get("circle"), "paper", 0.35, 0.1)
    _run(faster, create("mpc", config_from_dict({})))
    assert len(mpc._ROWS) == 2
    mpc._ROWS.clear()
    assert _run(circle, create("mpc", config_from_dict({}))).data.tobytes() == first.data.tobytes()
