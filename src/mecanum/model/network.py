"""The paper's 3-h-3 network (eq. 7) and its online back-propagation step (eq. 9).

    a1 = sigmoid(W1 x + b1),  u_n = W2 a1 + b2,  E = 1/2 |u_r - u_n|^2
    s2 = -(u_r - u_n);  s1 = a1 (1 - a1) * (W2^T s2)
    W2 -= alpha s2 a1^T;  b2 -= alpha s2;  W1 -= alpha s1 x^T;  b1 -= alpha s1

Parameters are kept flat in the order of ``weights.csv``: W1 (h x 3, row-major), b1 (h),
W2 (3 x h, row-major), b2 (3). :class:`FastNetwork` does this in plain Python floats (numpy
on 3x3 arrays costs about ten times more per step; h = 3 is unrolled); :class:`NumpyNetwork`
is the straightforward numpy version the fast one is tested against.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["FastNetwork", "step3", "forward3", "NumpyNetwork", "BatchNetwork", "ParamLayout", "param_names", "initial_params", "sigmoid"]


class ParamLayout:
    """Where each part of the flat parameter vector of a 3-h-3 network sits (``weights.csv`` order).

    ``w1``, ``b1``, ``w2``, ``b2``: slices of W1 (h x 3, row-major), b1 (h), W2 (3 x h,
    row-major), b2 (3); ``size`` = 7 h + 3; ``names`` the column names W1_ij, b1_i, W2_ij, b2_i.
    The one place the layout is spelled out.
    """

    def __init__(self, hidden: int = 3):
        h = self.hidden = int(hidden)
        self.w1 = slice(0, 3 * h)
        self.b1 = slice(3 * h, 4 * h)
        self.w2 = slice(4 * h, 7 * h)
        self.b2 = slice(7 * h, 7 * h + 3)
        self.size = 7 * h + 3

    @property
    def names(self) -> list[str]:
        h = self.hidden
        return ([f"W1_{i}{j}" for i in range(h) for j in range(3)] + [f"b1_{i}" for i in range(h)]
                + [f"W2_{i}{j}" for i in range(3) for j in range(h)] + [f"b2_{i}" for i in range(3)])

    def split(self, p):
        """Views (W1 (h, 3, ...), b1 (h, ...), W2 (3, h, ...), b2 (3, ...)) of parameters ``p`` (size, ...)."""
        h, rest = self.hidden, p.shape[1:]
        return p[self.w1].reshape((h, 3) + rest), p[self.b1], p[self.w2].reshape((3, h) + rest), p[self.b2]


def param_names(hidden: int = 3) -> list[str]:
    """Column names of the flat parameter vector: W1_ij, b1_i, W2_ij, b2_i (:class:`ParamLayout`)."""
    return ParamLayout(hidden).names


def initial_params(hidden: int = 3, init: str = "zeros", scale: float = 0.1, rng=None) -> list[float]:
    """Initial flat parameters: all zeros (the paper) or N(0, scale^2) from ``rng`` (a numpy Generator)."""
    n = ParamLayout(hidden).size
    if init == "zeros":
        return [0.0] * n
    if init == "random":
        if rng is None:
            raise ValueError("initial_params: init='random' needs rng, a numpy.random.Generator")
        return (scale * rng.standard_normal(n)).tolist()
    raise ValueError(f"network.init: must be zeros or random (got {init!r})")


def sigmoid(x):
    """Logistic function 1 / (1 + exp(-x)), overflow-safe for floats and arrays."""
    if isinstance(x, float):
        if x >= 0:
            return 1.0 / (1.0 + math.exp(-x))
        z = math.exp(x)
        return z / (1.0 + z)
    x = np.asarray(x, dtype=float)
    z = np.exp(-np.abs(x))
    return np.where(x >= 0, 1.0 / (1.0 + z), z / (1.0 + z))


def _sig(x: float) -> float:
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-x))
    z = math.exp(x)
    return z / (1.0 + z)


def step3(p, al, x0, x1, x2, r0, r1, r2):
    """:meth:`FastNetwork.train_step` for h = 3, unrolled on floats (the same arithmetic, in the same order):
    parameters ``p`` (24, ``weights.csv`` order), learning rate ``al``, input x, target u_r = r. Returns
    (the updated parameters as a new list, u_n before the update as u0, u1, u2, the cost before it)."""
    (w00, w01, w02, w10, w11, w12, w20, w21, w22, c0, c1, c2,
     v00, v01, v02, v10, v11, v12, v20, v21, v22, d0, d1, d2) = p
    a0 = _sig(w00 * x0 + w01 * x1 + w02 * x2 + c0)
    a1 = _sig(w10 * x0 + w11 * x1 + w12 * x2 + c1)
    a2 = _sig(w20 * x0 + w21 * x1 + w22 * x2 + c2)
    u0 = v00 * a0 + v01 * a1 + v02 * a2 + d0
    u1 = v10 * a0 + v11 * a1 + v12 * a2 + d1
    u2 = v20 * a0 + v21 * a1 + v22 * a2 + d2
    s0, s1_, s2_ = u0 - r0, u1 - r1, u2 - r2
    cost = 0.5 * (s0 * s0 + s1_ * s1_ + s2_ * s2_)
    h0 = a0 * (1.0 - a0) * (v00 * s0 + v10 * s1_ + v20 * s2_)
    h1 = a1 * (1.0 - a1) * (v01 * s0 + v11 * s1_ + v21 * s2_)
    h2 = a2 * (1.0 - a2) * (v02 * s0 + v12 * s1_ + v22 * s2_)
    g0, g1, g2 = al * s0, al * s1_, al * s2_
    k0, k1, k2 = al * h0, al * h1, al * h2
    p = [
        w00 - k0 * x0, w01 - k0 * x1, w02 - k0 * x2,
        w10 - k1 * x0, w11 - k1 * x1, w12 - k1 * x2,
        w20 - k2 * x0, w21 - k2 * x1, w22 - k2 * x2,
        c0 - k0, c1 - k1, c2 - k2,
        v00 - g0 * a0, v01 - g0 * a1, v02 - g0 * a2,
        v10 - g1 * a0, v11 - g1 * a1, v12 - g1 * a2,
        v20 - g2 * a0, v21 - g2 * a1, v22 - g2 * a2,
        d0 - g0, d1 - g1, d2 - g2,
    ]
    return p, u0, u1, u2, cost


def forward3(p, x0, x1, x2):
    """:meth:`FastNetwork.forward` for h = 3, unrolled on floats (the same arithmetic, in the same order:
    each output's ``sum`` of three products starts from 0, as the built-in does, then adds the bias)."""
    a0 = _sig(p[0] * x0 + p[1] * x1 + p[2] * x2 + p[9])
    a1 = _sig(p[3] * x0 + p[4] * x1 + p[5] * x2 + p[10])
    a2 = _sig(p[6] * x0 + p[7] * x1 + p[8] * x2 + p[11])
    return (0.0 + p[12] * a0 + p[13] * a1 + p[14] * a2 + p[21], 0.0 + p[15] * a0 + p[16] * a1 + p[17] * a2 + p[22],
            0.0 + p[18] * a0 + p[19] * a1 + p[20] * a2 + p[23])


class FastNetwork:
    """3-h-3 network in plain Python floats; ``params`` is the flat list (see module doc)."""

    def __init__(self, hidden: int = 3, params=None, learning_rate: float = 1.0):
        self.hidden = int(hidden)
        lay = ParamLayout(self.hidden)
        n = lay.size
        self._offsets = (lay.b1.start, lay.w2.start, lay.b2.start)  # where b1, W2, b2 start
        self.params = [0.0] * n if params is None else [float(v) for v in params]
        if len(self.params) != n:
            raise ValueError(f"network: expected {n} parameters for hidden={hidden} (got {len(self.params)})")
        self.learning_rate = float(learning_rate)

    def forward(self, x0: float, x1: float, x2: float) -> tuple[float, float, float]:
        """Network output u_n for input x (no update)."""
        h, p = self.hidden, self.params
        if h == 3:  # unrolled (:func:`forward3`)
            return forward3(p, x0, x1, x2)
        c, o, ob = self._offsets
        a = [_sig(p[3 * i] * x0 + p[3 * i + 1] * x1 + p[3 * i + 2] * x2 + p[c + i]) for i in range(h)]
        return tuple(sum(p[o + r * h + i] * a[i] for i in range(h)) + p[ob + r] for r in range(3))

    def train_step(self, x0, x1, x2, r0, r1, r2):
        """One step of eq. 9 toward target u_r = (r0, r1, r2).

        Returns (u_n before the update as a 3-tuple, cost E before the update).
        """
        if self.hidden == 3:  # unrolled (:func:`step3`: the same arithmetic, in the same order)
            self.params, u0, u1, u2, cost = step3(self.params, self.learning_rate, x0, x1, x2, r0, r1, r2)
            return (u0, u1, u2), cost
        h, p, al = self.hidden, list(self.params), self.learning_rate
        c, o, ob = self._offsets
        a = [_sig(p[3 * i] * x0 + p[3 * i + 1] * x1 + p[3 * i + 2] * x2 + p[c + i]) for i in range(h)]
        u = [sum(p[o + r * h + i] * a[i] for i in range(h)) + p[ob + r] for r in range(3)]
        s2 = [u[0] - r0, u[1] - r1, u[2] - r2]
        cost = 0.5 * (s2[0] * s2[0] + s2[1] * s2[1] + s2[2] * s2[2])
        s1 = [a[i] * (1.0 - a[i]) * (p[o + i] * s2[0] + p[o + h + i] * s2[1] + p[o + 2 * h + i] * s2[2])
              for i in range(h)]
        for r in range(3):
            g = al * s2[r]
            for i in range(h):
                p[o + r * h + i] -= g * a[i]
            p[ob + r] -= g
        for i in range(h):
            g = al * s1[i]
            p[3 * i] -= g * x0
            p[3 * i + 1] -= g * x1
            p[3 * i + 2] -= g * x2
            p[c + i] -= g
        self.params = p  # a new list: callers may keep the old one as "the weights used at this step"
        return (u[0], u[1], u[2]), cost


class NumpyNetwork:
    """The same network written plainly with numpy arrays (the test oracle and batch reference)."""

    def __init__(self, hidden: int = 3, params=None, learning_rate: float = 1.0):
        lay = ParamLayout(hidden)
        self.hidden = lay.hidden
        p = np.zeros(lay.size) if params is None else np.asarray(params, dtype=float)
        self.W1, self.b1, self.W2, self.b2 = (v.copy() for v in lay.split(p))
        self.learning_rate = float(learning_rate)

    @property
    def params(self) -> np.ndarray:
        """Flat parameters in the ``weights.csv`` order."""
        return np.concatenate([self.W1.ravel(), self.b1, self.W2.ravel(), self.b2])

    def forward(self, x) -> np.ndarray:
        """Output u_n (3,) for input x (3,)."""
        return self.W2 @ sigmoid(self.W1 @ np.asarray(x, dtype=float) + self.b1) + self.b2

    def cost(self, x, ur) -> float:
        """E = 1/2 |u_r - u_n|^2."""
        e = np.asarray(ur, dtype=float) - self.forward(x)
        return 0.5 * float(e @ e)

    def gradients(self, x, ur):
        """Back-propagated dE/dW1, dE/db1, dE/dW2, dE/db2 (eq. 9's s_m a_(m-1)^T and s_m)."""
        x = np.asarray(x, dtype=float)
        a1 = sigmoid(self.W1 @ x + self.b1)
        un = self.W2 @ a1 + self.b2
        s2 = -(np.asarray(ur, dtype=float) - un)
        s1 = a1 * (1 - a1) * (self.W2.T @ s2)
        return np.outer(s1, x), s1, np.outer(s2, a1), s2

    def train_step(self, x, ur):
        """One step of eq. 9; returns (u_n before the update, E before the update)."""
        un = self.forward(x)
        cost = self.cost(x, ur)
        gW1, gb1, gW2, gb2 = self.gradients(x, ur)
        al = self.learning_rate
        self.W1 -= al * gW1
        self.b1 -= al * gb1
        self.W2 -= al * gW2
        self.b2 -= al * gb2
        return un, cost


# --- the batch twin: B networks trained at once, in FastNetwork's order --------------------
def exp_libm(x: np.ndarray) -> np.ndarray:
    """exp by Python's ``math.exp`` element by element: bit-identical to :class:`FastNetwork`, slow."""
    return np.fromiter(map(math.exp, x.ravel().tolist()), dtype=float, count=x.size).reshape(x.shape)


def sigmoid_like_scalar(z: np.ndarray, exp=np.exp) -> np.ndarray:
    """The sigmoid by the operations of the scalar ``_sig`` (one branch per sign), for arrays."""
    e = exp(-np.abs(z))
    # numerator 1 where z >= 0, else e (e <= 1 for z >= 0 and e > 0 for z < 0): a branch-free select
    return np.maximum(e, z >= 0.0) / (1.0 + e)


class BatchNetwork:
    """:meth:`FastNetwork.train_step` for B networks at once, and the guard of the neural controller.

    ``params`` (B, P) initial parameters (``weights.csv`` order, :class:`ParamLayout`);
    ``learning_rate``, ``weight_bound``, ``output_bound``: (B,). The parameters are held as
    ``P`` (P, B) so each weight is a contiguous row; ``exp`` is ``np.exp`` or :func:`exp_libm`.
    Each rollout does the arithmetic of the scalar network in its order (reductions over an
    outer axis add the rows one after another, left to right).
    """

    def __init__(self, hidden: int, params, learning_rate, weight_bound, output_bound, exp=np.exp):
        self.layout = ParamLayout(hidden)
        self.P = np.ascontiguousarray(np.asarray(params, dtype=float).T)  # (P, B)
        self.W1, self.c1, self.W2, self.d2 = self.layout.split(self.P)
        self.learning_rate = learning_rate
        self.bound, self.out_bound = weight_bound, output_bound
        self._bmin, self._omin = float(weight_bound.min()), float(output_bound.min())
        self.exp = exp
        self._pbound = float(np.abs(self.P).max())  # an upper bound of every |weight| (see check)
        self._step = (np.zeros(1), np.zeros(1))

    def forward(self, XI: np.ndarray) -> np.ndarray:
        """Outputs u_n (3, B) for inputs ``XI`` (3, B), summed over hidden units left to right."""
        act = sigmoid_like_scalar(np.add.reduce(self.W1 * XI[None, :, :], axis=1) + self.c1, self.exp)  # (h, B)
        return self._out(act)

    def _out(self, act):
        W2 = self.W2
        u = W2[:, 0] * act[0]
        for i in range(1, self.layout.hidden):
            u += W2[:, i] * act[i]
        u += self.d2
        return u

    def train_step(self, XI: np.ndarray, R: np.ndarray):
        """One step of eq. 9 toward targets ``R`` (3, B): (u_n before the update, s = u_n - R, cost)."""
        W1, c1, W2, d2, al = self.W1, self.c1, self.W2, self.d2, self.learning_rate
        act = sigmoid_like_scalar(np.add.reduce(W1 * XI[None, :, :], axis=1) + c1, self.exp)  # (h, B)
        u = self._out(act)
        s = u - R
        cost = 0.5 * np.add.reduce(s * s, axis=0)
        back = W2[0] * s[0]  # (h, B)
        back += W2[1] * s[1]
        back += W2[2] * s[2]
        kk = al * (act * (1.0 - act) * back)
        gg = al * s
        for j in range(3):
            W1[:, j] -= kk * XI[j]
        c1 -= kk
        for r in range(3):
            W2[r] -= gg[r] * act
        d2 -= gg
        self._step = (kk, max(1.0, np.abs(XI).max()), gg)
        return u, s, cost

    def check(self, u: np.ndarray):
        """The guard (``NeuralController._ok``) after :meth:`train_step`: (None when every rollout
        passes, else the (B,) pass mask; the (B,) max |u_n| or None).

        Fast path: every rollout within the smallest bounds (NaN fails every test). For the
        weights an upper bound of max |p| is carried from step to step: each update moves a
        weight by at most max(|kk| max(1, |input|), |gg|) (|act| < 1), plus rounding; only
        when that bound reaches the smallest weight_bound is P itself scanned
        (docs/decisions.md#batch-guard).
        """
        P = self.P
        kk, xmax, gg = self._step
        step_max = max(np.abs(kk).max() * xmax, np.abs(gg).max())
        pbound = (self._pbound + step_max) * (1.0 + 1e-12)
        if not pbound <= self._bmin:
            pbound = max(P.max(), -P.min())
        self._pbound = pbound
        if np.abs(u).max() <= self._omin and pbound <= self._bmin:
            return None, None
        umax = np.max(np.abs(u), axis=0)
        bound = self.bound
        return (umax <= self.out_bound) & (np.max(P, axis=0) <= bound) & (np.min(P, axis=0) >= -bound), umax
