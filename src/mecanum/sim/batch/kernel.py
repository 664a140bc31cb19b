"""One step of one rollout, compiled with numba: the pieces :mod:`mecanum.sim.batch.compiled` runs.

Each function is :mod:`mecanum.sim.batch.loop`'s arithmetic for one rollout, in its order, with
libm's ``exp``/``sin``/``cos`` (the single loop's ``math``): the numpy loop's numbers with
``exact_exp=True``, bit for bit (docs/decisions.md#batch-numba). :func:`step` takes a rollout's
state as values and returns the new one (no per-step write to memory but the network's weights), so
that two rollouts' steps placed side by side form two independent dependency chains. A network whose
hidden units are identical bit for bit (the paper's zero start) is held in the state as 10 values and
trained as one unit (:func:`sym_start`, :func:`_train_sym`): the same numbers, a third of the work.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_FOUR_PI = 4.0 * math.pi
OK, DIVERGED, POSE = 0, 1, 2  # a step's outcome (run_block maps the last two to STATUS codes)
# A rollout's sums, in the order of the (B, 23) sums table: ``track`` (16, Sums.add's) then ``nets``
# (7, the network's): e_max(3) e_sq(3) e_sum(3) e_abs(3) pos_qmax pos_sq effort wmax | du_max(3) dw_max
# cost cost_max guard.
NTRACK, NNET = 16, 7
NO_TRACK, NO_NETS = (0.0,) * NTRACK, (0.0,) * NNET  # the sums before the first step
# Every function is inlined into the block's one compiled call, which runs without numba's reference
# counting (_nrt=False: it allocates nothing; with it, every step made atomic incref/decref calls for the
# arrays it handles, about 15 % of the step).
compiled_part = njit(cache=True, inline="always", error_model="numpy", _nrt=False)
# Columns of the (B, 16) gains table: a (3), b (3), c_v, c_w, learning rate, weight and output bounds,
# noise sigmas (2), the squared pose-jump allowance, and the model's lever arm and 1 / r.
# Columns of the (n, 7) reference table: x_d, y_d, phi_d, vx_d, vy_d, Omega_d, the schedules' speed.


@compiled_part
def _wrap(a):
    """:func:`~mecanum.model.geometry.wrap_angle_scalar`, by the exact subtractions of
    :func:`~mecanum.model.geometry.wrap_angle_like_scalar` for |y| < 4 pi (fmod otherwise)."""
    y = a + _PI
    if y > -_FOUR_PI and y < _FOUR_PI:  # (NaN fails both)
        w = y
        if w >= _TWO_PI:
            w -= _TWO_PI
        if w <= -_TWO_PI:
            w += _TWO_PI
        if w < 0.0:
            w += _TWO_PI
    else:
        w = np.fmod(y, _TWO_PI)
        if w < 0.0:
            w += _TWO_PI
    w -= _PI
    if w <= -_PI:
        w += _TWO_PI
    return w


@compiled_part
def _sig(z):
    if z >= 0.0:
        return 1.0 / (1.0 + math.exp(-z))
    e = math.exp(z)
    return e / (1.0 + e)


@compiled_part
def _law(sched, g, vxd, vyd, omd, speed, erx, ery, eph):
    """The reference law (``law_rows``, its schedule ``sched``: 0 constant, 1 error, 2 speed) for
    robot-frame errors; ``g`` the rollout's gains row (a, b, c_v, c_w). Returns (V_x, V_y, Omega)."""
    if sched == 0:
        k0, k1, k2 = g[0], g[1], g[2]
    elif sched == 1:
        k0, k1, k2 = g[0] + g[3] * abs(erx), g[1] + g[4] * abs(ery), g[2] + g[5] * abs(eph)
    else:
        extra = g[6] * abs(speed) + g[7] * abs(omd)
        k0, k1, k2 = g[0] + extra, g[1] + extra, g[2] + extra
    c, s = math.cos(eph), math.sin(eph)
    if vyd == 0.0:
        return vxd * c + k0 * erx, vxd * s + k1 * ery, omd + k2 * eph
    return vxd * c - vyd * s + k0 * erx, vxd * s + vyd * c + k1 * ery, omd + k2 * eph


@compiled_part
def _forward(p, h, x0, x1, x2, act):
    """The hidden activations (into ``act``) and the output u_n of the network ``p`` (``BatchNetwork``'s order)."""
    for i in range(h):
        act[i] = _sig(p[3 * i] * x0 + p[3 * i + 1] * x1 + p[3 * i + 2] * x2 + p[3 * h + i])
    o = 4 * h
    u0, u1, u2 = p[o] * act[0], p[o + h] * act[0], p[o + 2 * h] * act[0]
    for i in range(1, h):
        u0 += p[o + i] * act[i]
        u1 += p[o + h + i] * act[i]
        u2 += p[o + 2 * h + i] * act[i]
    return u0 + p[7 * h], u1 + p[7 * h + 1], u2 + p[7 * h + 2]


@compiled_part
def _train(p, h, al, x0, x1, x2, r0, r1, r2, act):
    """One step of eq. 9 (``BatchNetwork.train_step``) toward (r0, r1, r2): (u_n before it, its cost)."""
    u0, u1, u2 = _forward(p, h, x0, x1, x2, act)
    s0, s1, s2 = u0 - r0, u1 - r1, u2 - r2
    cost = 0.5 * (s0 * s0 + s1 * s1 + s2 * s2)
    o = 4 * h
    for i in range(h):
        kk = al * (act[i] * (1.0 - act[i]) * (p[o + i] * s0 + p[o + h + i] * s1 + p[o + 2 * h + i] * s2))
        p[3 * i] -= kk * x0
        p[3 * i + 1] -= kk * x1
        p[3 * i + 2] -= kk * x2
        p[3 * h + i] -= kk
    g0, g1, g2 = al * s0, al * s1, al * s2
    for i in range(h):
        p[o + i] -= g0 * act[i]
        p[o + h + i] -= g1 * act[i]
        p[o + 2 * h + i] -= g2 * act[i]
    p[7 * h] -= g0
    p[7 * h + 1] -= g1
    p[7 * h + 2] -= g2
    return u0, u1, u2, cost


@compiled_part
def _weights_ok(p, wb):
    """Every weight (an array, or a symmetric network's 10 values) finite and within +-wb
    (``BatchNetwork.check``'s max <= wb and min >= -wb)."""
    m = 0.0
    nan = False
    for v in p:
        m = max(m, abs(v))  # (max may drop a NaN: counted apart)
        nan |= v != v
    return m <= wb and not nan


@compiled_part
def _same(a, b):
    """a and b the same double (0.0 and -0.0 differ; NaN is never the same)."""
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


@compiled_part
def sym_start(p, h):
    """(whether the h hidden units of the network ``p`` are identical bit for bit, its 10 distinct values
    (W1's row, b1's value, W2's three row values, b2); see :func:`_train_sym`)."""
    o = 4 * h
    q = (p[0], p[1], p[2], p[3 * h], p[o], p[o + h], p[o + 2 * h], p[7 * h], p[7 * h + 1], p[7 * h + 2])
    for i in range(1, h):
        if not (_same(p[3 * i], p[0]) and _same(p[3 * i + 1], p[1]) and _same(p[3 * i + 2], p[2])
                and _same(p[3 * h + i], p[3 * h]) and _same(p[o + i], p[o]) and _same(p[o + h + i], p[o + h])
                and _same(p[o + 2 * h + i], p[o + 2 * h])):
            return False, q
    return True, q


@compiled_part
def sym_store(q, p, h):
    """The symmetric network ``q`` written back into its ``h``-unit weight row ``p``."""
    wa, wb, wc, cc, va, vb, vc, d0, d1, d2 = q
    o = 4 * h
    for i in range(h):
        p[3 * i], p[3 * i + 1], p[3 * i + 2], p[3 * h + i] = wa, wb, wc, cc
        p[o + i], p[o + h + i], p[o + 2 * h + i] = va, vb, vc
    p[7 * h], p[7 * h + 1], p[7 * h + 2] = d0, d1, d2


@compiled_part
def _forward_sym(q, h, x0, x1, x2):
    """:func:`_forward` on a symmetric network ``q``: one unit's activation stands for the h identical ones,
    and each output's h equal products are still added left to right. (a, u_n)."""
    wa, wb, wc, cc, va, vb, vc, d0, d1, d2 = q
    a = _sig(wa * x0 + wb * x1 + wc * x2 + cc)
    t0, t1, t2 = va * a, vb * a, vc * a
    u0, u1, u2 = t0, t1, t2
    for _ in range(1, h):
        u0 += t0
        u1 += t1
        u2 += t2
    return a, u0 + d0, u1 + d1, u2 + d2


@compiled_part
def _train_sym(q, h, al, x0, x1, x2, r0, r1, r2):
    """:func:`_train` on a symmetric network ``q`` (its 10 values): every unit's update is the same
    operations on the same numbers, so the network stays symmetric and one unit's update is all of them.
    (q after it, u_n before it, its cost)."""
    a, u0, u1, u2 = _forward_sym(q, h, x0, x1, x2)
    s0, s1, s2 = u0 - r0, u1 - r1, u2 - r2
    cost = 0.5 * (s0 * s0 + s1 * s1 + s2 * s2)
    wa, wb, wc, cc, va, vb, vc, d0, d1, d2 = q
    kk = al * (a * (1.0 - a) * (va * s0 + vb * s1 + vc * s2))
    g0, g1, g2 = al * s0, al * s1, al * s2
    q = (wa - kk * x0, wb - kk * x1, wc - kk * x2, cc - kk, va - g0 * a, vb - g1 * a, vc - g2 * a,
         d0 - g0, d1 - g1, d2 - g2)
    return q, u0, u1, u2, cost


@compiled_part
def _guard_sym(q, h, g, x0, x1, x2, r0, r1, r2, flags):
    """:func:`_guard` on a symmetric network ``q`` (its 10 values hold every weight): (q after the step,
    u_n, cost, verdict); the fallback restores q from before the step, still symmetric."""
    learn_first, fallback = flags[1], flags[2]
    ob = g[10]
    q1, u0, u1, u2, cost = _train_sym(q, h, g[8], x0, x1, x2, r0, r1, r2)
    if learn_first:
        _, u0, u1, u2 = _forward_sym(q1, h, x0, x1, x2)
    out_ok = abs(u0) <= ob and abs(u1) <= ob and abs(u2) <= ob
    if out_ok and _weights_ok(q1, g[9]):
        return q1, u0, u1, u2, cost, 0
    if not fallback:
        return q1, u0, u1, u2, cost, 2 if out_ok else 3
    return q, r0, r1, r2, cost, 1


@compiled_part
def _wheels(vx, vy, om, inv_r, lever, wmax):
    """``Robot.wheel_speeds_rows``: IK, then saturation when ``wmax`` is finite: (FL, FR, RL, RR, peak)."""
    lo = lever * om
    vmv, vpv = vx - vy, vx + vy
    w0, w1, w2, w3 = (vmv - lo) * inv_r, (vpv + lo) * inv_r, (vpv - lo) * inv_r, (vmv + lo) * inv_r
    peak = max(max(abs(w0), abs(w1)), max(abs(w2), abs(w3)))
    if peak > wmax:
        k = wmax / peak
        w0, w1, w2, w3 = w0 * k, w1 * k, w2 * k, w3 * k
        peak = max(max(abs(w0), abs(w1)), max(abs(w2), abs(w3)))
    return w0, w1, w2, w3, peak


@compiled_part
def _plant(x, y, phi, w0, w1, w2, w3, rad, lever, dt, exact, c, s):
    """``kinematic_step_rows``: true radii ``rad`` -> body twist -> the SE(2) step; the new pose."""
    s0, s1, s2, s3 = w0 * rad[0], w1 * rad[1], w2 * rad[2], w3 * rad[3]
    vx = 0.25 * (s0 + s1 + s2 + s3)
    vy = 0.25 * (-s0 + s1 + s2 - s3)
    om = 0.25 * (-s0 + s1 - s2 + s3) / lever
    if exact:
        th = om * dt
        if abs(th) < 1e-6:
            th2 = th * th
            a, b = 1.0 - th2 / 6.0, th / 2.0 - th2 * th / 24.0
        else:
            a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th
        dxr, dyr = (a * vx - b * vy) * dt, (b * vx + a * vy) * dt
    else:
        dxr, dyr = vx * dt, vy * dt
    return x + c * dxr - s * dyr, y + s * dxr + c * dyr, _wrap(phi + om * dt)


@compiled_part
def _track(t, ex, ey, eph, w0, w1, w2, w3, peak):
    """``Sums.add``: step k's true errors and wheel speeds added to a rollout's sums ``t`` (the new sums)."""
    a0, a1, a2 = abs(ex), abs(ey), abs(eph)
    q0, q1 = ex * ex, ey * ey
    pq = q0 + q1
    return (max(t[0], a0), max(t[1], a1), max(t[2], a2), t[3] + q0, t[4] + q1, t[5] + eph * eph,
            t[6] + ex, t[7] + ey, t[8] + eph, t[9] + a0, t[10] + a1, t[11] + a2,
            max(t[12], pq), t[13] + pq, t[14] + (abs(w0) + abs(w1) + abs(w2) + abs(w3)), max(t[15], peak))


@compiled_part
def _nets(t, d0, d1, d2, cost, fell, g):
    """``NeuralRows``' sums ``t`` after a step: |u_r - u_n| (d), the training cost, one more fallback if ``fell``."""
    return (max(t[0], d0), max(t[1], d1), max(t[2], d2),
            max(t[3], (d0 + d1 + g[14] * d2) * g[15]),  # (lever, 1 / r of the model)
            cost, max(t[5], cost), t[6] + 1.0 if fell else t[6])


@compiled_part
def _jumped(mx, my, px, py, k, jump2):
    """``BatchMeasurement.check`` for one rollout: non-finite, or jumped from the previous measurement."""
    if not (np.isfinite(mx) and np.isfinite(my)):
        return True
    if k > 0:
        ddx, ddy = mx - px, my - py
        return ddx * ddx + ddy * ddy > jump2
    return False


@compiled_part
def _guard(p, before, h, g, x0, x1, x2, r0, r1, r2, flags, act):
    """The neural controller's step (``NeuralRows.command``) after the law: train toward the law's
    correction r, then the guard. Returns (u_n, cost, verdict): 0 kept, 1 fell back (u_n = r),
    2 the rollout stops on its weights, 3 on its output."""
    learn_first, fallback = flags[1], flags[2]
    wb, ob = g[9], g[10]
    if fallback:
        for j in range(p.size):
            before[j] = p[j]
    u0, u1, u2, cost = _train(p, h, g[8], x0, x1, x2, r0, r1, r2, act)
    if learn_first:
        u0, u1, u2 = _forward(p, h, x0, x1, x2, act)
    out_ok = abs(u0) <= ob and abs(u1) <= ob and abs(u2) <= ob
    if out_ok and _weights_ok(p, wb):
        return u0, u1, u2, cost, 0
    if not fallback:
        return u0, u1, u2, cost, 2 if out_ok else 3
    for j in range(p.size):
        p[j] = before[j]
    return r0, r1, r2, cost, 1


@compiled_part
def step(k, st, run, roll):
    """Step k of one rollout: its state ``st`` = (pose, track, nets, q) -> (outcome, the state after it).

    pose = (x, y, phi, the previous measurement's x, y); q = a symmetric network's 10 values
    (:func:`sym_start`; unused otherwise); ``run`` = (refs, dt, controller 0/1/2, model constants
    (1/r, lever, wheel-speed limit), Z, flags), the block's; ``roll`` = (gains row, weights (trained in
    place unless symmetric), Z row or -1, true radii, act and before (scratch), info row, whether the
    network is symmetric), the rollout's. On a stop (DIVERGED, POSE) the state returned is the one
    before step k and the info row holds what the message needs."""
    (x, y, phi, px, py), track, nets, q = st
    refs, dt, ctl, consts, Z, flags = run
    g, p, zrow, rad, act, before, info, sym = roll
    xd, yd, phd, vxd, vyd, omd = refs[k, 0], refs[k, 1], refs[k, 2], refs[k, 3], refs[k, 4], refs[k, 5]
    ex, ey, eph = xd - x, yd - y, _wrap(phd - phi)
    c, s = math.cos(phi), math.sin(phi)
    mx, my, mph, mex, mey, meph, mc, ms = x, y, phi, ex, ey, eph, c, s
    if zrow >= 0:
        mx, my, mph = x + g[11] * Z[zrow, k, 0], y + g[11] * Z[zrow, k, 1], _wrap(phi + g[12] * Z[zrow, k, 2])
    if _jumped(mx, my, px, py, k, g[13]) or not np.isfinite(mph):
        info[0], info[1], info[2], info[3], info[4] = mx, my, mph, px, py
        return POSE, st
    if zrow >= 0:
        mex, mey, meph = xd - mx, yd - my, _wrap(phd - mph)
        mc, ms = math.cos(mph), math.sin(mph)
    vx, vy, om = vxd, vyd, omd
    if ctl > 0:
        erx, ery = mc * mex + ms * mey, -ms * mex + mc * mey
        vx, vy, om = _law(flags[3], g, vxd, vyd, omd, refs[k, 6], erx, ery, meph)
        if ctl == 2:
            r0, r1, r2 = vxd - vx, vyd - vy, omd - om
            x0, x1 = (mex, mey) if flags[0] else (erx, ery)  # the network's input frame: world or robot
            if sym:
                q, u0, u1, u2, cost, verdict = _guard_sym(q, flags[5], g, x0, x1, meph, r0, r1, r2, flags)
            else:
                u0, u1, u2, cost, verdict = _guard(p, before, flags[5], g, x0, x1, meph, r0, r1, r2, flags, act)
            if verdict >= 2:
                info[0] = verdict - 2.0  # whether the output was the reason
                return DIVERGED, st
            nets = _nets(nets, abs(r0 - u0), abs(r1 - u1), abs(r2 - u2), cost, verdict == 1, g)
            vx, vy, om = vxd - u0, vyd - u1, omd - u2
    w0, w1, w2, w3, peak = _wheels(vx, vy, om, consts[0], consts[1], consts[2])
    track = _track(track, ex, ey, eph, w0, w1, w2, w3, peak)
    x, y, phi = _plant(x, y, phi, w0, w1, w2, w3, rad, consts[1], dt, flags[4], c, s)
    return OK, ((x, y, phi, mx, my), track, nets, q)
