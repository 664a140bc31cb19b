"""The compiled batch kernel (backend="numba", extra ``fast``) against the numpy reference.

Its numbers are the numpy loop's with exact_exp=True bit for bit (both use libm's exp), and the
default numpy loop's to 1e-12 (docs/decisions.md#batch-numba). One small trajectory keeps the
runs short; the kernel is compiled once per machine (numba's on-disk cache).
"""

import math
import os

import numpy as np
import pytest

pytest.importorskip("numba", reason="the fast extra (numba) is not installed: pip install 'mecanum[fast]'")

from mecanum.config import ConfigError  # noqa: E402
from mecanum.sim.batch.loop import BatchSimulation, Perturbation, batch_from_configs  # noqa: E402
from test_batch import TOL, _cfg  # noqa: E402  (the batch tests' circle run and tolerance)


def _same(a, b, msg=""):
    """Every output of two batch results equal, bit for bit (NaN where both are NaN)."""
    for key in a.metrics:
        assert np.array_equal(a.metrics[key], b.metrics[key], equal_nan=True), f"{msg} {key}"
    assert np.array_equal(a.status, b.status) and np.array_equal(a.fail_step, b.fail_step), msg
    assert a.messages == b.messages, msg
    assert np.array_equal(a.final_pose, b.final_pose), msg


def _close(a, b, msg=""):
    for key in a.metrics:
        np.testing.assert_allclose(a.metrics[key], b.metrics[key], rtol=TOL, atol=TOL, err_msg=f"{msg} {key}")


MIXED = [
    ({}, Perturbation(noise=(0.001, 0.002))),
    ({"network": {"learning_rate": 0.7}}, Perturbation(offset=(-0.1, 0.2, math.radians(-10)))),
    ({"network": {"init": "random", "seed": 5, "init_scale": 0.2}, "simulation": {"seed": 7}},
     Perturbation(noise=(0.003, math.radians(0.3)), radius_error=(0.0, 0.02, 0.0, -0.01))),
    ({"controller": {"a": [4.0, 2.0, 2.5], "b": [0.0, 5.0, 8.0]}, "simulation": {"seed": 9}},
     Perturbation(offset=(0.05, -0.1, 0.15), noise=(0.004, 0.008))),
    ({"network": {"weight_bound": 50.0, "learning_rate": 0.5}}, Perturbation(radius_error=(-0.02, 0.01, 0.0, 0.05))),
    ({"network": {"learning_rate": 5.0}}, Perturbation()),  # diverges (guard stop)
    ({"network": {"weight_bound": 3.0, "learning_rate": 2.0}}, Perturbation(offset=(0.2, -0.15, 0.26))),  # weights
    ({"controller": {"type": "nn"}}, Perturbation(noise=(0.3, 0.0))),  # a measurement that jumps: pose_error
]


def test_mixed_batch_is_the_exact_numpy_loop_bit_for_bit():
    """Offsets, noise, radius errors, random weights, gains, learning rates, divergences and bad poses."""
    cfgs, perts = [_cfg(**b) for b, _ in MIXED], [p for _, p in MIXED]
    fast = batch_from_configs(cfgs, perts, backend="numba").run()
    _same(fast, batch_from_configs(cfgs, perts, exact_exp=True).run())
    assert fast.status_names()[5:] == ["diverged", "diverged", "pose_error"]
    ok = fast.status == 0
    ref = batch_from_configs(cfgs, perts).run()  # the default numpy loop: its np.exp, to 1e-12
    for key in fast.metrics:
        np.testing.assert_allclose(fast.metrics[key][ok], ref.metrics[key][ok], rtol=TOL, atol=TOL, err_msg=key)


def test_a_stop_in_either_place_of_a_pair_leaves_its_partner_exact():
    """Rollouts run two at a time: a rollout that diverges or hits a bad pose first or second in its
    pair, both of a pair stopping, and an odd last rollout alone, each exactly as the numpy loop."""
    order = [5, 0, 1, 7, 6, 5, 2, 6, 7, 3, 4]  # (MIXED's 5, 6 diverge, 7 a bad pose)
    cfgs, perts = [_cfg(**MIXED[i][0]) for i in order], [MIXED[i][1] for i in order]
    fast = batch_from_configs(cfgs, perts, backend="numba").run()
    _same(fast, batch_from_configs(cfgs, perts, exact_exp=True).run())
    assert fast.status_names() == [("ok", "diverged", "pose_error")[(i >= 5) + (i == 7)] for i in order]


@pytest.mark.parametrize("body", [
    {"controller": {"schedule": "constant", "a": [1.0, 2.0, 3.0]}},
    {"controller": {"schedule": "speed", "c_v": 2.0, "c_w": 0.5}},
    {"network": {"order": "learn-then-act", "input_frame": "world", "init": "random", "seed": 2}},
    {"network": {"hidden": 5, "init": "random", "seed": 1}, "simulation": {"integrator": "euler"}},
    {"network": {"learning_rate": 3.0, "guard": "fallback", "weight_bound": 30.0}},
    {"controller": {"type": "reference"}, "robot": {"max_wheel_speed": 11.0}},
    {"controller": {"type": "feedforward"}},
])
def test_structural_settings_are_the_exact_numpy_loop(body):
    cfgs = [_cfg(**body), _cfg(**body)]
    perts = [Perturbation(), Perturbation(offset=(0.15, -0.1, 0.2), noise=(0.003, 0.004))]
    fast = batch_from_configs(cfgs, perts, backend="numba").run()
    _same(fast, batch_from_configs(cfgs, perts, exact_exp=True).run(), str(body))
    _close(fast, batch_from_configs(cfgs, perts).run(), str(body))
    if "fallback" in str(body):
        assert fast.metrics["guard_events"][0] > 100  # the guard did fire, often


def test_blocks_and_logged_runs_give_the_same_numbers():
    """More rollouts than a block (noisy ones in parts), and a logged run (the exact numpy loop)."""
    cfg = _cfg()
    traj_kw = dict(noise=[(0.002, 0.003) if i % 2 else (0.0, 0.0) for i in range(13)], seeds=np.arange(13),
                   initial_pose=[(0.01 * i, 0.0, 0.0) for i in range(13)])
    from mecanum.sim.build import build_robot, build_trajectory

    traj, robot = build_trajectory(cfg), build_robot(cfg)
    whole = BatchSimulation(traj, robot, 13, backend="numba", **traj_kw)
    parts = BatchSimulation(traj, robot, 13, backend="numba", **traj_kw)
    parts.block = 4
    a, b = whole.run(), parts.run()
    _same(a, b)
    logged = BatchSimulation(traj, robot, 13, backend="numba", **traj_kw).run(logs=True)
    _same(a, logged)
    assert len(logged.results) == 13 and len(logged.results[0]) == traj.steps


def test_unknown_backend_is_one_config_error():
    cfg = _cfg()
    with pytest.raises(ConfigError, match="^backend: must be one of numpy, numba"):
        batch_from_configs([cfg], backend="cuda")


def test_sweep_with_the_numba_backend_equals_the_default(tmp_path):
    """`mecanum sweep --backend numba`: the same rows as the numpy default, to 1e-12."""
    import csv

    from mecanum.cli import main

    rows = {}
    for backend in ("numpy", "numba"):
        out = tmp_path / backend
        assert main(["sweep", "tests/data/tiny_sweep.toml", "--out", str(out), "--no-figures", "--no-progress",
                     "--workers", "1", "--backend", backend]) == 0
        with open(out / "results.csv", newline="") as fh:
            rows[backend] = list(csv.DictReader(fh))
    assert len(rows["numba"]) == len(rows["numpy"]) == 3
    for a, b in zip(rows["numpy"], rows["numba"]):
        assert a.keys() == b.keys() and a["status"] == b["status"] and a["message"] == b["message"]
        for key, v in a.items():
            try:
                x, y = float(v), float(b[key])
            except ValueError:
                assert v == b[key], key
                continue
            assert math.isclose(x, y, rel_tol=TOL, abs_tol=TOL), (key, v, b[key])


def _sym_rows(h, rng):
    """Network starts for h hidden units: (rows, which the kernel holds as one unit, learning rates)."""
    from mecanum.sim.batch.kernel import sym_start  # (compiled: callable from Python too)

    n = 7 * h + 3
    zero = np.zeros(n)
    out_only = zero.copy()
    out_only[4 * h + 1] = 0.01  # W2[0, 1]: only one output weight differs
    neg_zero = zero.copy()
    neg_zero[3] = -0.0  # W1[1, 0] = -0.0 beside W1[0, 0] = 0.0: not the same bits
    q = 0.3 * rng.standard_normal(10)  # a symmetric start that is not zero
    sym = np.concatenate([np.tile(q[0:3], h), np.full(h, q[3]), np.repeat(q[4:7], h), q[7:10]])
    rows = [zero, 0.2 * rng.standard_normal(n), out_only, neg_zero, sym, zero, sym, zero]
    rates = [0.1, 0.1, 0.1, 0.1, 0.1, 5.0, 0.7, 0.1]  # (the sixth diverges)
    return np.array(rows), [bool(sym_start(r, h)[0]) for r in rows], rates


@pytest.mark.parametrize("body", [
    {}, {"order": "learn-then-act"}, {"guard": "fallback", "weight_bound": 30.0}, {"hidden": 5}, {"hidden": 1},
])
def test_symmetric_and_asymmetric_networks_mixed_are_the_exact_numpy_loop(body):
    """Rollouts whose hidden units are identical bit for bit (the zero start, a symmetric non-zero one:
    the kernel trains one unit for all) beside asymmetric ones (a random start, one output weight or one
    zero's sign apart: the general path), with noise, a diverging one and an odd last one. Nothing but
    training changes the weights and training keeps a symmetric network symmetric, so a rollout keeps
    its path from its first step to its last."""
    from mecanum.sim.build import build_robot, build_trajectory

    h = body.get("hidden", 3)
    rows, sym, rates = _sym_rows(h, np.random.default_rng(3))
    if h > 1:
        assert sym == [True, False, False, False, True, True, True, True]
    cfg = _cfg()
    traj, robot = build_trajectory(cfg), build_robot(cfg)
    flags = {k: v for k, v in body.items() if k != "hidden"}
    noise = [(0.002, 0.003) if i % 3 == 1 else (0.0, 0.0) for i in range(8)]
    for B in (8, 7):
        kw = dict(hidden=h, params=rows[:B], learning_rate=rates[:B], noise=noise[:B], seeds=np.arange(B), **flags)
        fast = BatchSimulation(traj, robot, B, backend="numba", **kw).run()
        _same(fast, BatchSimulation(traj, robot, B, exact_exp=True, **kw).run(), f"{body} B={B}")
        if "guard" not in body:
            assert fast.status_names()[5] == "diverged" and 0 < fast.fail_step[5] < traj.steps


@pytest.mark.parametrize("h", [3, 5])
def test_one_unit_for_a_symmetric_network_is_the_general_step_bit_for_bit(h):
    """The kernel's step of a symmetric network (its 10 values) against the general step on its
    weights expanded: u_n, cost, the guard's verdict and every weight after it, over states drawn from
    tiny to beyond the bounds, both orders and both guards."""
    from mecanum.sim.batch.kernel import _guard, _guard_sym, sym_start, sym_store

    rng = np.random.default_rng(11)
    verdicts = set()
    for t in range(3000):
        q = tuple(rng.standard_normal(10) * 10.0 ** rng.uniform(-3, 1))
        p = np.zeros(7 * h + 3)
        sym_store(q, p, h)
        assert sym_start(p, h) == (True, q)
        x = rng.standard_normal(6) * 10.0 ** rng.uniform(-3, 0.5)
        g = np.zeros(16)
        g[8:11] = 10.0 ** rng.uniform(-2, 0.5), 10.0 ** rng.uniform(-0.5, 1.5), 10.0 ** rng.uniform(-1, 1)
        flags = np.array([0, t % 2, (t // 2) % 2, 0, 1, h], dtype=np.int64)
        want = _guard(p, np.empty_like(p), h, g, *x, flags, np.empty(h))
        q1, *got = _guard_sym(q, h, g, *x, flags)
        sym_store(q1, after := np.zeros_like(p), h)
        assert tuple(got) == tuple(want) and np.array_equal(after, p), (t, q, x, g[8:11], flags)
        verdicts.add(want[-1])
    assert verdicts == {0, 1, 2, 3}  # kept, fell back, stopped on the weights, on the output


def test_the_kernel_digest_is_the_one_compiled_py_names():
    """numba's on-disk cache of run_rollouts is checked against compiled.py only: an edit of kernel.py
    must change compiled.py too (KERNEL_SHA256), else a stale compiled kernel could run."""
    from mecanum.sim.batch import compiled

    digest = compiled.kernel_digest()
    assert compiled.KERNEL_SHA256 == digest, f"kernel.py changed: set KERNEL_SHA256 = {digest!r} in compiled.py"
    assert compiled.CACHE and type(compiled.run_rollouts._cache).__name__ != "NullCache"


def test_a_kernel_that_does_not_match_its_digest_is_compiled_without_the_disk_cache(tmp_path):
    """A kernel.py whose digest is not compiled.py's (edited without the line): the cache is off."""
    import shutil
    import subprocess
    import sys

    import mecanum

    pkg = tmp_path / "mecanum"
    shutil.copytree(mecanum.__path__[0], pkg, ignore=shutil.ignore_patterns("__pycache__"))
    with open(pkg / "sim" / "batch" / "kernel.py", "a", encoding="utf-8") as fh:
        fh.write("\n# an edit\n")
    code = "from mecanum.sim.batch import compiled; print(compiled.CACHE, compiled.run_rollouts._cache.__class__.__name__)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONPATH": str(tmp_path)}, cwd=tmp_path).stdout
    assert out.split() == ["False", "NullCache"]
