"""The fused step (issue 19, docs/decisions.md#fused-step): the paper controller's fused kernels and the
fused closed loop give the general code's numbers bit for bit, keep the guard's guarantee, and are taken
where they should be."""

import itertools
import math
import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mecanum.config import load_config
from mecanum.controllers import nn_fused
from mecanum.controllers.neural import NeuralController
from mecanum.controllers.reference import ErrorGains, ReferenceController
from mecanum.sim.build import build_controller, build_simulation, build_trajectory, run_config


class PlainSupervisor(ReferenceController):
    """The reference law as it is, but not the exact type the kernels stand for: the general code runs."""


def bits(values) -> bytes:
    """The doubles as bytes: 0.0 and -0.0 differ, a NaN equals itself."""
    return struct.pack(f"{len(values)}d", *values)


def pair(params, gains=((3.0, 3.0, 3.0), (5.0, 5.0, 5.0)), lr=1.0, **kw):
    """Two equal controllers: one the kernels may drive, one on the general code."""
    return [NeuralController(3, lr, params, sup(ErrorGains(*gains)), **kw) for sup in (ReferenceController,
                                                                                      PlainSupervisor)]


finite = st.floats(-2.0, 2.0, allow_nan=False)


@settings(max_examples=120, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from(["zeros", "sym", "random"]), st.sampled_from(["robot", "world"]),
       st.floats(0.0, 3.0), st.booleans(), st.sampled_from(["act-then-learn", "learn-then-act"]))
def test_command_equals_general_code(seed, start, frame, lr, exact_hits, order):
    """command() through a kernel: the same twist, log values and parameters as the general code, step
    after step (the symmetric kernel from symmetric starts), signed zeros included, in either order."""
    rng = np.random.default_rng(seed)
    if start == "zeros":
        p = [0.0] * 24
    elif start == "sym":
        p = nn_fused.expand((rng.standard_normal(10) * 0.5).tolist())
    else:
        p = (rng.standard_normal(24) * 0.5).tolist()
    fast, general = pair(p, ((1.0, 2.0, 3.0), (0.5, 4.0, 0.0)), lr=lr, input_frame=frame, guard="fallback",
                         order=order)
    for k in range(30):
        ref = tuple((rng.standard_normal(6) * 0.5).tolist())
        pose = ref[:3] if exact_hits and k % 3 == 0 else tuple((np.array(ref[:3]) + rng.standard_normal(3) * 0.2))
        if exact_hits and k % 5 == 0:
            ref = (ref[0], ref[1], ref[2], 0.0, -0.0, 0.0)
        a, b = fast.command(k, 0.1 * k, pose, ref), general.command(k, 0.1 * k, pose, ref)
        assert bits(a) == bits(b)
        assert bits(fast.log_values()) == bits(general.log_values())
        assert bits(fast.net.params) == bits(general.net.params)
    assert fast.guard_events == general.guard_events
    kernels = (nn_fused.kernel_sym_lf, nn_fused.kernel_full_lf) if order == "learn-then-act" else \
        (nn_fused.kernel_sym, nn_fused.kernel_full)
    assert fast._plan[0] is kernels[start == "random"]  # the kernel that ran
    assert general._plan is None


def test_symmetric_states():
    q = tuple(float(i) for i in range(10))
    assert nn_fused.symmetric(nn_fused.expand(q)) == q
    assert nn_fused.symmetric([0.0] * 24) == (0.0,) * 10
    p = [0.0] * 24
    p[3] = -0.0  # unit 1's first weight: the same number, another double
    assert nn_fused.symmetric(p) is None
    p = nn_fused.expand(q)
    p[16] += 1e-12
    assert nn_fused.symmetric(p) is None
    assert nn_fused.symmetric([math.nan] * 24) is None
    assert nn_fused.symmetric([0.0] * 31) is None


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(1e-3, 1e3), st.floats(1e-3, 1e3), st.floats(0.5, 1.0 + 1e-6),
       st.booleans(), st.booleans())
def test_kernel_guard_is_sufficient(seed, ob, wb, scale, sym, lf):
    """Whenever a kernel's ``ok`` passes, the exact guard passes: every |u_n| applied within the output bound
    and every updated weight finite and within the weight bound (states drawn up to the bounds)."""
    rng = np.random.default_rng(seed)
    ctl = NeuralController(3, 1.0, None, None, weight_bound=wb, output_bound=ob)
    q = (rng.uniform(-1, 1, 10) * wb * scale / math.sqrt(10)).tolist()
    state = tuple(q) if sym else nn_fused.expand(q)
    x = rng.standard_normal(5) * scale
    ob2, wbm = nn_fused.bounds(ob, wb)
    kern = ((nn_fused.kernel_sym_lf, nn_fused.kernel_full_lf) if lf else
            (nn_fused.kernel_sym, nn_fused.kernel_full))[not sym]
    new, u0, u1, u2, _, _, _, ok, *_ = kern(state, float(rng.uniform(0, 2)), nn_fused.gains(ErrorGains()),
                                            *x.tolist(), 0.3, 0.0, 0.1, ob2, wbm)
    if ok:
        assert ctl._ok((u0, u1, u2), nn_fused.expand(new) if sym else new)


def test_kernel_guard_rejects_what_the_guard_rejects():
    ob2, wbm = nn_fused.bounds(10.0, 1.0)
    g = nn_fused.gains(ErrorGains())
    for bad in (math.nan, math.inf, 1.0000001, -1.0000001):
        q = (0.1,) * 9 + (bad,)
        for sym, full in ((nn_fused.kernel_sym, nn_fused.kernel_full),
                          (nn_fused.kernel_sym_lf, nn_fused.kernel_full_lf)):
            assert not sym(q, 0.0, g, 0.1, 0.1, 0.1, 0.1, 0.1, 0.3, 0.0, 0.1, ob2, wbm)[7]
            assert not full(nn_fused.expand(q), 0.0, g, 0.1, 0.1, 0.1, 0.1, 0.1, 0.3, 0.0, 0.1, ob2, wbm)[7]


def test_guard_stop_and_fallback_through_the_kernel():
    """A diverging step under the kernel: the exact guard still stops (naming the step) or falls back."""
    for guard, order in itertools.product(("stop", "fallback"), ("act-then-learn", "learn-then-act")):
        fast, general = pair(None, lr=10.0, guard=guard, weight_bound=0.5, order=order)
        outs = []
        for ctl in (fast, general):
            try:
                outs.append([ctl.command(k, 0.1 * k, (0.0, 0.0, 0.0), (0.3, 0.2, 0.5, 0.3, 0.0, 0.1))
                             for k in range(5)] + [ctl.guard_events])
            except Exception as e:  # noqa: BLE001 - the same error from both
                outs.append(repr(e))
        assert outs[0] == outs[1]
        assert ("diverged at step" in outs[0]) if guard == "stop" else outs[0][-1]


#: (controller, scenario, configuration changes, fused steps expected: all but the first, some, or none)
CASES = [
    ("nn", "nominal", {}, "all"),
    ("nn", "nominal", {"trajectory.heading": "constant", "trajectory.heading_constant": 0.5}, "all"),
    ("nn", "nominal", {"trajectory.heading_offset": math.pi / 2}, "all"),
    ("nn", "push", {}, "all"),
    ("nn", "wheel_mismatch", {"simulation.integrator": "euler"}, "all"),
    ("nn", "noise", {}, "all"),
    ("nn", "noise", {"network.input_frame": "world", "robot.max_wheel_speed": 12.0}, "all"),
    ("nn_random", "offset", {}, "all"),
    ("nn", "offset", {"network.guard": "fallback", "network.weight_bound": 0.1}, "some"),
    ("nn", "push", {"scenario.push_distance": 0.3, "simulation.max_pose_jump": 0.1,
                    "simulation.on_bad_pose": "hold"}, "some"),
    ("nn", "lag_saturation", {}, "none"),
    ("nn_learn_first", "nominal", {}, "none"),
    ("nn", "nominal", {"simulation.sensor": "odometry"}, "none"),
]


def _state(sim, result):
    ctl, plant = sim.controller, sim.plant
    info = {k: v for k, v in result.info.items() if k != "fused_steps"}
    return (result.columns, result.data.tobytes(), bits(result.final_pose), repr(info), bits(sim.pose),
            bits(sim.measured), sim._good, sim.k, repr(sim.rng.bit_generator.state), bits(plant.pose), plant.t,
            bits(plant._w), bits(plant._theta), plant._next_push, bits(ctl.net.params), bits(ctl.log_values()))


@pytest.mark.parametrize("controller, scenario, changes, expect", CASES)
def test_fused_loop_gives_the_general_loop_bit_for_bit(controller, scenario, changes, expect):
    cfg = load_config().replace(**changes) if changes else load_config()
    traj = build_trajectory(cfg)
    runs = []
    for fused in (True, False):
        ctl = build_controller(cfg, controller)
        if not fused:  # the reference: every step by the general code, the controller's too
            ctl.supervisor = PlainSupervisor(ctl.supervisor.schedule)
        sim = build_simulation(cfg, traj, ctl, scenario)
        sim.fused = fused
        res = sim.run(cfg.simulation.seed)
        runs.append((res.info["fused_steps"], _state(sim, res)))
    (count, fused_state), (zero, general_state) = runs
    assert zero == 0
    assert fused_state == general_state
    assert {"all": count == traj.steps - 1, "some": 0 < count < traj.steps - 1, "none": count == 0}[expect], count


def test_the_default_run_takes_the_fused_loop():
    """Every step but the first (no previous measurement to check a jump against) of the default run is
    fused; timing the controller (the bench) takes the general loop."""
    cfg = load_config()
    res = run_config(cfg)
    assert res.info["fused_steps"] == res.steps - 1 > 1000
    assert run_config(cfg, time_controller=True).info["fused_steps"] == 0
