"""The batch loop compiled with numba (extra ``fast``): ``BatchSimulation(..., backend="numba")``.

One compiled call runs every step of every rollout of a block, two rollouts side by side (each
rollout's state held as values, :func:`mecanum.sim.batch.kernel.step`; no per-step Python or numpy
call, no allocation, no reference counting), so the out-of-order core overlaps two independent
step-to-step chains; a rollout that stops leaves its partner to go on alone. Each rollout does the
single loop's arithmetic in its order, element for element :mod:`mecanum.sim.batch.loop`'s
operations, with libm's ``exp``/``sin``/``cos`` (the single loop's ``math``): so its numbers
are those of the numpy loop with ``exact_exp=True``, bit for bit (tested), and agree with the
default numpy loop (numpy's own SIMD ``exp``) to its stated 1e-12 (docs/decisions.md#batch-numba).
The numpy loop stays the reference; numba is imported only when this module is.

Covers what :class:`~mecanum.sim.batch.loop.BatchSimulation` covers, for summary runs (the
metric sums, status, failure step, final pose); the few per-step logged reruns go through the
numpy loop with ``exact_exp=True`` (the same bits).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from mecanum.sim.batch.kernel import (DIVERGED, NNET, NO_NETS, NO_TRACK, NTRACK, OK, compiled_part, step, sym_start,
                                     sym_store)

NSUMS = NTRACK + NNET
#: SHA-256 of kernel.py. numba checks its on-disk cache of :func:`run_rollouts` against this file's
#: time stamp and size only, not against kernel.py, whose functions are compiled into it: a kernel edit
#: must change this line too (a test fails until it does), so this file changes and the cache is
#: rebuilt. Should the two disagree anyway (kernel.py edited, this line not), the on-disk cache is not
#: used at all: compiled afresh in each process, never stale code (docs/decisions.md#batch-numba).
KERNEL_SHA256 = "33905c8d7d9b8d4bd3395d2adf8296ef00c5a5dbb2fcb9e28cc28838c1efcac2"


def kernel_digest() -> str:
    """SHA-256 of kernel.py as it is on disk."""
    import hashlib
    from pathlib import Path

    return hashlib.sha256((Path(__file__).parent / "kernel.py").read_bytes()).hexdigest()


CACHE = kernel_digest() == KERNEL_SHA256
NOISE_PART = 256  # noisy rollouts run this many at a time (their draws: 26 kB per rollout of 1,072 steps)


@compiled_part
def _roll(i, run, ins):
    """Rollout i's part of the block's inputs (gains, weights, Z row, radii, info row), its scratch
    rows (the hidden activations; the weights before a step, for the fallback guard), and whether its
    network is symmetric (then its weights are held as values in its state: :func:`_start`)."""
    gains, P, zrows, radii, info, act, before = ins
    sym = run[2] == 2 and sym_start(P[i], run[5][5])[0]
    return gains[i], P[i], zrows[i], radii[i], act[i], before[i], info[i], sym


@compiled_part
def _start(i, Q, run, roll):
    """Rollout i's state before its first step: its initial pose, no previous measurement, sums 0, and
    its network's 10 values if it is symmetric (a symmetric network stays so: kernel._train_sym)."""
    q = sym_start(roll[1], run[5][5])[1] if roll[7] else (0.0,) * 10
    return (Q[i, 0], Q[i, 1], Q[i, 2], 0.0, 0.0), NO_TRACK, NO_NETS, q


@compiled_part
def _end(i, o, k, st, roll, run, outs):
    """Rollout i's results: outcome ``o`` at step ``k`` (-1 when it finished), final pose, sums; a
    symmetric network's weights back into its row."""
    acc, Q, outcome, step_of = outs
    (x, y, phi, _, _), track, nets, q = st
    if roll[7]:
        sym_store(q, roll[1], run[5][5])
    outcome[i], step_of[i] = o, (-1 if o == OK else k)
    Q[i, 0], Q[i, 1], Q[i, 2] = x, y, phi
    for j in range(NTRACK):
        acc[i, j] = track[j]
    for j in range(NNET):
        acc[i, NTRACK + j] = nets[j]


@compiled_part
def _alone(i, k, st, run, roll, outs):
    """Rollout i from step k (its state then: ``st``) to its end or stop."""
    o = OK
    while k < run[0].shape[0]:
        o, st = step(k, st, run, roll)
        if o != OK:
            break
        k += 1
    _end(i, o, k, st, roll, run, outs)


@compiled_part
def _pair(a, b, run, ins, outs):
    """Rollouts a and b step by step side by side (two independent dependency chains for the
    out-of-order core to overlap); when one stops, the other goes on alone."""
    ra, rb = _roll(a, run, ins), _roll(b, run, ins)
    sa, sb = _start(a, outs[1], run, ra), _start(b, outs[1], run, rb)
    oa = ob = OK
    k = 0
    while k < run[0].shape[0]:
        oa, sa = step(k, sa, run, ra)
        ob, sb = step(k, sb, run, rb)
        if oa != OK or ob != OK:
            break
        k += 1
    for i, o, st, roll in ((a, oa, sa, ra), (b, ob, sb, rb)):
        if o == OK:
            _alone(i, k + 1, st, run, roll, outs)
        else:
            _end(i, o, k, st, roll, run, outs)


@njit(cache=CACHE, error_model="numpy", _nrt=False)
def run_rollouts(refs, dt, ctl, gains, P, consts, Z, zrows, radii, flags, acc, Q, outcome, step, info, act, before):
    """Every rollout of a block, two at a time (see the module doc); results into the (B, ...)
    output arrays ``acc`` (metric sums), ``Q`` (poses: start in, final out), ``outcome``, ``step``
    and ``info`` (what a failure's message needs); ``act``, ``before``: scratch rows."""
    run, ins, outs = (refs, dt, ctl, consts, Z, flags), (gains, P, zrows, radii, info, act, before), (acc, Q, outcome, step)
    B = Q.shape[0]
    for a in range(0, B - 1, 2):
        _pair(a, a + 1, run, ins, outs)
    if B % 2:
        roll = _roll(B - 1, run, ins)
        _alone(B - 1, 0, _start(B - 1, Q, run, roll), run, roll, outs)


def run_block(sim):
    """A :class:`~mecanum.sim.batch.loop.BatchSimulation` block (at most ``block`` rollouts) run by
    :func:`run_rollouts`: (metric sums as ``Sums.totals()``, the network's as ``NeuralRows.totals()``
    or None, status, fail_step, messages, final poses)."""
    from mecanum.controllers.neural import divergence_message
    from mecanum.sim.batch.parts import DIVERGED, POSE_ERROR
    from mecanum.sim.loop import pose_error_message, pose_problem, step_motion

    traj, robot, B = sim.trajectory, sim.robot, sim.B
    n = traj.steps
    x, y, phi, vx, vy, om = (np.asarray(v, dtype=float)[:n] for v in (traj.x, traj.y, traj.phi, traj.vx, traj.vy,
                                                                      traj.omega))
    speed = np.where(vy == 0.0, np.abs(vx), np.sqrt(vx * vx + vy * vy))  # reference_speed's, row by row
    refs = np.ascontiguousarray(np.column_stack([x, y, phi, vx, vy, om, speed]))
    ctl = ("feedforward", "reference", "nn").index(sim.controller)
    motion = step_motion(traj)
    jump2 = (sim.max_pose_jump + motion) ** 2  # (BatchMeasurement's)
    noise = sim.noise if sim.noise is not None else np.zeros((B, 2))
    gains = np.ascontiguousarray(np.column_stack([sim.a, sim.b, sim.c_v, sim.c_w, sim.learning_rate, sim.weight_bound, sim.output_bound,
                             noise, jump2, np.full(B, robot.lever), np.full(B, 1.0 / robot.wheel_radius)]))
    wmax = robot.max_wheel_speed
    consts = np.array([1.0 / robot.wheel_radius, robot.lever, np.inf if wmax is None else wmax])
    flags = np.array([sim.world_input, sim.learn_first, sim.fallback, ("constant", "error", "speed").index(sim.schedule),
                      sim.exact, sim.hidden], dtype=np.int64)
    acc, Q, info = np.zeros((B, NSUMS)), np.array(sim.initial_pose, dtype=float, order="C"), np.zeros((B, 5))
    outcome, step = np.zeros(B, dtype=np.int64), np.full(B, -1, dtype=np.int64)
    P = np.array(sim.params, dtype=float, order="C") if ctl == 2 else np.zeros((B, 1))
    radii = np.array(sim.wheel_radii, dtype=float, order="C")  # (every array C-ordered: one compiled signature)
    act, before = np.empty((B, max(sim.hidden, 1))), np.empty_like(P)  # (the kernel allocates nothing)
    part = B if sim.noise is None else NOISE_PART  # noisy rollouts: their draws held for NOISE_PART at a time
    for lo in range(0, B, part):
        hi = min(lo + part, B)
        zrows, Z = _noise(sim, lo, hi, refs.shape[0])
        run_rollouts(refs, traj.dt, ctl, gains[lo:hi], P[lo:hi], consts, Z, zrows, radii[lo:hi], flags, acc[lo:hi],
                     Q[lo:hi], outcome[lo:hi], step[lo:hi], info[lo:hi], act[lo:hi], before[lo:hi])
    status = np.zeros(B, dtype=np.int64)
    messages: list = [None] * B
    for i in np.flatnonzero(outcome).tolist():
        k = int(step[i])
        if outcome[i] == DIVERGED:
            status[i] = DIVERGED
            messages[i] = divergence_message(k, k * traj.dt, bool(info[i, 0]), sim.output_bound[i],
                                             sim.weight_bound[i])
        else:
            status[i] = POSE_ERROR
            mx, my, mph = info[i, 0], info[i, 1], info[i, 2]
            good = None if k == 0 else (info[i, 3], info[i, 4])
            messages[i] = pose_error_message(k, mx, my, mph, pose_problem(mx, my, mph, good, jump2[i], motion))
    T = acc.T
    sums = (T[0:3], T[3:6], T[6:9], T[9:12], np.sqrt(T[12]), T[13], T[14], T[15])
    nn = (T[16:19], T[19], T[20], T[21], T[22]) if ctl == 2 else None
    return sums, nn, status, step, messages, Q


def _noise(sim, lo, hi, n):
    """(row in Z of each rollout lo..hi-1, or -1; Z (noisy ones, n steps, 3)): each noisy rollout's
    ``default_rng(seed)`` standard normals, 3 a step in order (``noise_source``'s draws)."""
    zrows = np.full(hi - lo, -1, dtype=np.int64)
    if sim.noise is None:
        return zrows, np.zeros((1, n, 3))
    nz = sim.noise[lo:hi]
    noisy = np.flatnonzero((nz[:, 0] != 0.0) | (nz[:, 1] != 0.0))
    Z = np.empty((max(1, len(noisy)), n, 3))
    for j, i in enumerate(noisy.tolist()):
        Z[j] = np.random.default_rng(int(sim.seeds[lo + i])).standard_normal((n, 3))
        zrows[i] = j
    return zrows, Z
