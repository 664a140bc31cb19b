"""The paper's controller fused into one scalar kernel per step: the reference law, the 3-3-3 network's
forward pass and back-propagation step, and a cheap sufficient guard (docs/decisions.md#fused-step).

:class:`~mecanum.controllers.neural.NeuralController` and the fused closed loop
(:mod:`mecanum.sim.fused`) call these for the settings where they are exact (:func:`eligible`):
hidden = 3, ``act-then-learn`` (the controller also has ``learn-then-act`` twins, :func:`kernel_sym_lf` and
:func:`kernel_full_lf`, which the fused loop does not take), the supervisor a plain
:class:`~mecanum.controllers.reference.ReferenceController` with :class:`ErrorGains`. Each does the
floating-point operations of the general code (``tracking_errors``, ``ReferenceController.law``,
``FastNetwork.train_step``) in the same order, so its results are those bit for bit.

Two kernels, one signature: :func:`kernel_full` takes the 24 parameters (``weights.csv`` order);
:func:`kernel_sym` takes the 10 distinct values of a *symmetric* parameter vector, one whose three
hidden units are identical bit for bit (every row of W1 the same, b1 constant, every row of W2
constant). The paper's zero start is symmetric and every update keeps it so (each unit does the same
operations on the same numbers), so one unit's arithmetic stands for three; see :func:`symmetric`.

Both return ``(state', u0, u1, u2, r0, r1, r2, ok)``: the updated state, u_n before the update, the
supervisor's correction u_r (the cost before the update is 1/2 |u_n - u_r|^2, left to the caller), and
``ok``. ``ok`` is a *sufficient*
test of the guard: the sum of squares of u_n below the output bound squared and the Euclidean norm of
the updated weights (``math.hypot``, one C call) below the weight bound, each with a margin larger than
their rounding, prove every |u_n| within the output bound and every weight finite and within the
weight bound (NaN and inf fail it). When ``ok`` is False nothing is decided:
the caller runs the general code for that step, whose exact guard stops, falls back or goes on.
"""

from __future__ import annotations

from math import cos, exp, hypot, sin

from mecanum.controllers.reference import ErrorGains, ReferenceController
from mecanum.model.network import forward3, step3

__all__ = ["eligible", "gains", "bounds", "symmetric", "expand", "kernel_sym", "kernel_full", "kernel_sym_lf",
           "kernel_full_lf", "SYM_INDEX"]

#: Where each of the 24 parameters sits among the 10 distinct values of a symmetric state.
SYM_INDEX = (0, 1, 2, 0, 1, 2, 0, 1, 2, 3, 3, 3, 4, 4, 4, 5, 5, 5, 6, 6, 6, 7, 8, 9)
#: The margin under the bounds (far above the few roundings of a sum of squares or of a norm).
_MARGIN = 1.0 - 1e-9


def eligible(ctl, learn_first: bool = False) -> bool:
    """Whether the kernels of the order ``learn_first`` (:func:`kernel_sym` and :func:`kernel_full` for
    act-then-learn, the ``_lf`` ones for learn-then-act) compute exactly what ``ctl.command`` (a
    NeuralController) does."""
    sup = getattr(ctl, "supervisor", None)
    return (ctl.net.hidden == 3 and bool(ctl.learn_first) == learn_first and type(sup) is ReferenceController
            and type(sup.schedule) is ErrorGains)


def gains(schedule) -> tuple:
    """The ``ErrorGains`` as the kernels take them: (a_1, a_2, a_3, b_1, b_2, b_3)."""
    return (*schedule.a, *schedule.b)


def bounds(out_bound: float, weight_bound: float) -> tuple[float, float]:
    """The kernels' ``ob2``, ``wbm``: the output bound squared and the weight bound, each less the margin."""
    return out_bound * out_bound * _MARGIN, weight_bound * _MARGIN


def _same(a: float, b: float) -> bool:
    """a and b the same double (0.0 and -0.0 differ; NaN is never symmetric)."""
    return a == b and (a != 0.0 or str(a) == str(b))


def symmetric(p) -> tuple | None:
    """The 10 distinct values of the 24 parameters ``p`` if its hidden units are identical bit for bit
    (:data:`SYM_INDEX`), else None."""
    if len(p) != 24:
        return None
    q = tuple(p[i] for i in (0, 1, 2, 9, 12, 15, 18, 21, 22, 23))
    return q if all(_same(p[i], q[j]) for i, j in enumerate(SYM_INDEX)) else None


def expand(q) -> list[float]:
    """The 24 parameters (``weights.csv`` order) of the symmetric state ``q``."""
    wa, wb, wc, cc, va, vb, vc, d0, d1, d2 = q
    return [wa, wb, wc, wa, wb, wc, wa, wb, wc, cc, cc, cc, va, va, va, vb, vb, vb, vc, vc, vc, d0, d1, d2]


def kernel_sym(q, al, g, x0, x1, eph, exr, eyr, vxd, vyd, omd, ob2, wbm):
    """One step of the paper's controller on a symmetric state ``q`` (module docstring).

    ``al`` the learning rate, ``g`` :func:`gains`, (x0, x1, eph) the network's input, (exr, eyr, eph) the
    robot-frame error, (vxd, vyd, omd) the reference body twist, ``ob2``, ``wbm`` :func:`bounds`.
    """
    a0, a1, a2, b0, b1, b2 = g
    ce, se = cos(eph), sin(eph)  # the law (ReferenceController.law with ErrorGains), u_r = twist_d - law
    r0 = vxd - (vxd * ce - vyd * se + (a0 + b0 * abs(exr)) * exr)
    r1 = vyd - (vxd * se + vyd * ce + (a1 + b1 * abs(eyr)) * eyr)
    r2 = omd - (omd + (a2 + b2 * abs(eph)) * eph)
    wa, wb, wc, cc, va, vb, vc, d0, d1, d2 = q
    z = wa * x0 + wb * x1 + wc * eph + cc
    if z >= 0.0:  # the sigmoid, as network._sig
        a = 1.0 / (1.0 + exp(-z))
    else:
        a = exp(z)
        a = a / (1.0 + a)
    p0, p1, p2 = va * a, vb * a, vc * a  # W2 a + b2: three equal terms per row, added left to right
    u0, u1, u2 = p0 + p0 + p0 + d0, p1 + p1 + p1 + d1, p2 + p2 + p2 + d2
    s0, s1, s2 = u0 - r0, u1 - r1, u2 - r2
    kk = al * (a * (1.0 - a) * (va * s0 + vb * s1 + vc * s2))
    g0, g1, g2 = al * s0, al * s1, al * s2
    wa, wb, wc, cc = wa - kk * x0, wb - kk * x1, wc - kk * eph, cc - kk
    va, vb, vc, d0, d1, d2 = va - g0 * a, vb - g1 * a, vc - g2 * a, d0 - g0, d1 - g1, d2 - g2
    q = (wa, wb, wc, cc, va, vb, vc, d0, d1, d2)
    return q, u0, u1, u2, r0, r1, r2, u0 * u0 + u1 * u1 + u2 * u2 <= ob2 and hypot(*q) <= wbm


def kernel_full(p, al, g, x0, x1, eph, exr, eyr, vxd, vyd, omd, ob2, wbm):
    """:func:`kernel_sym` for any 24 parameters ``p`` (a list; the state returned is a new list)."""
    a0, a1, a2, b0, b1, b2 = g
    ce, se = cos(eph), sin(eph)
    r0 = vxd - (vxd * ce - vyd * se + (a0 + b0 * abs(exr)) * exr)
    r1 = vyd - (vxd * se + vyd * ce + (a1 + b1 * abs(eyr)) * eyr)
    r2 = omd - (omd + (a2 + b2 * abs(eph)) * eph)
    p, u0, u1, u2, _ = step3(p, al, x0, x1, eph, r0, r1, r2)
    return p, u0, u1, u2, r0, r1, r2, u0 * u0 + u1 * u1 + u2 * u2 <= ob2 and hypot(*p) <= wbm


def kernel_sym_lf(q, al, g, x0, x1, eph, exr, eyr, vxd, vyd, omd, ob2, wbm):
    """:func:`kernel_sym` in the learn-then-act order: the same step, then the updated network's output (as
    ``FastNetwork.forward``: :func:`~mecanum.model.network.forward3`'s sums start from 0.0) is the one applied
    and guarded. Returns ``(state', n0, n1, n2, r0, r1, r2, ok, u0, u1, u2)``: n the output applied, u the
    output before the update (the log's cost is 1/2 |u - u_r|^2)."""
    a0, a1, a2, b0, b1, b2 = g
    ce, se = cos(eph), sin(eph)  # (kernel_sym, line for line)
    r0 = vxd - (vxd * ce - vyd * se + (a0 + b0 * abs(exr)) * exr)
    r1 = vyd - (vxd * se + vyd * ce + (a1 + b1 * abs(eyr)) * eyr)
    r2 = omd - (omd + (a2 + b2 * abs(eph)) * eph)
    wa, wb, wc, cc, va, vb, vc, d0, d1, d2 = q
    z = wa * x0 + wb * x1 + wc * eph + cc
    if z >= 0.0:
        a = 1.0 / (1.0 + exp(-z))
    else:
        a = exp(z)
        a = a / (1.0 + a)
    p0, p1, p2 = va * a, vb * a, vc * a
    u0, u1, u2 = p0 + p0 + p0 + d0, p1 + p1 + p1 + d1, p2 + p2 + p2 + d2
    s0, s1, s2 = u0 - r0, u1 - r1, u2 - r2
    kk = al * (a * (1.0 - a) * (va * s0 + vb * s1 + vc * s2))
    g0, g1, g2 = al * s0, al * s1, al * s2
    wa, wb, wc, cc = wa - kk * x0, wb - kk * x1, wc - kk * eph, cc - kk
    va, vb, vc, d0, d1, d2 = va - g0 * a, vb - g1 * a, vc - g2 * a, d0 - g0, d1 - g1, d2 - g2
    z = wa * x0 + wb * x1 + wc * eph + cc  # the updated network's forward pass (forward3)
    if z >= 0.0:
        a = 1.0 / (1.0 + exp(-z))
    else:
        a = exp(z)
        a = a / (1.0 + a)
    p0, p1, p2 = va * a, vb * a, vc * a
    n0, n1, n2 = 0.0 + p0 + p0 + p0 + d0, 0.0 + p1 + p1 + p1 + d1, 0.0 + p2 + p2 + p2 + d2
    q = (wa, wb, wc, cc, va, vb, vc, d0, d1, d2)
    return q, n0, n1, n2, r0, r1, r2, n0 * n0 + n1 * n1 + n2 * n2 <= ob2 and hypot(*q) <= wbm, u0, u1, u2


def kernel_full_lf(p, al, g, x0, x1, eph, exr, eyr, vxd, vyd, omd, ob2, wbm):
    """:func:`kernel_sym_lf` for any 24 parameters ``p`` (a list; the state returned is a new list)."""
    a0, a1, a2, b0, b1, b2 = g
    ce, se = cos(eph), sin(eph)
    r0 = vxd - (vxd * ce - vyd * se + (a0 + b0 * abs(exr)) * exr)
    r1 = vyd - (vxd * se + vyd * ce + (a1 + b1 * abs(eyr)) * eyr)
    r2 = omd - (omd + (a2 + b2 * abs(eph)) * eph)
    p, u0, u1, u2, _ = step3(p, al, x0, x1, eph, r0, r1, r2)
    n0, n1, n2 = forward3(p, x0, x1, eph)
    return p, n0, n1, n2, r0, r1, r2, n0 * n0 + n1 * n1 + n2 * n2 <= ob2 and hypot(*p) <= wbm, u0, u1, u2
