"""Bezier curves of any degree: points, exact derivatives (hodograph), curvature, length.

The paper's path (eqs. 12-13) is one Bezier curve over 14 control points (degree 13).
:class:`PiecewiseBezier` joins Bezier pieces end to end (PathPlanner's paths: cubic pieces;
``trajectory.bezier = "cubic"`` reads ``control_points`` that way, :func:`cubic_pieces`).
Evaluation uses de Casteljau's algorithm, numerically stable for any degree; derivatives
of any order are exact via the hodograph (differences of control points), never finite
differences.
"""

from __future__ import annotations


import numpy as np

from mecanum.errors import ConfigError
from mecanum.paths.curves import Curve

__all__ = ["Bezier", "PiecewiseBezier", "cubic_pieces", "MAX_CONTROL_POINTS", "MAX_COORDINATE"]

#: The most control points a Bezier path may have (degree 63): de Casteljau costs points^2 per
#: sample, and beyond a few dozen points one point barely moves the curve (docs/decisions.md#bezier-degree).
MAX_CONTROL_POINTS = 64
#: The largest |x| or |y| of a control point (m): 1000 km, far beyond any robot's run, far below
#: where squares of coordinates overflow (decisions#physical-ranges).
MAX_COORDINATE = 1e6


def _de_casteljau(points: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Evaluate the curve with control points ``(n+1, 2)`` at parameters ``u`` (m,) -> ``(m, 2)``."""
    if len(points) == 0:
        return np.zeros((len(u), 2))
    u = np.asarray(u, dtype=float)
    n1, m = len(points), len(u)
    b = np.empty((n1, 2, m))  # point i, coordinate, sample: each level's slice is contiguous
    b[:] = np.asarray(points, dtype=float)[:, :, None]
    omu = 1.0 - u
    left, right = np.empty((n1 - 1, 2, m)), np.empty((n1 - 1, 2, m))
    for k in range(n1 - 1, 0, -1):  # b_i <- (1 - u) b_i + u b_(i+1), i < k, in buffers (no temporaries)
        np.multiply(b[:k], omu, out=left[:k])
        np.multiply(b[1:k + 1], u, out=right[:k])
        np.add(left[:k], right[:k], out=b[:k])
    return b[0].T.copy()


def _count(points) -> int | None:
    """len(points) without converting them (None for what has no length)."""
    try:
        return len(points)
    except TypeError:
        return None


class Bezier(Curve):
    """A planar Bezier curve P(u), u in [0, 1].

    Parameters
    ----------
    control_points : array_like, shape (n+1, 2)
        Control points in metres; the degree is n >= 1. Finite values only.
    """

    def __init__(self, control_points):
        n = _count(control_points)
        if n is not None and n > MAX_CONTROL_POINTS:
            raise ConfigError(f"trajectory.control_points: at most {MAX_CONTROL_POINTS} points (got {n}); a long "
                              "path needs fewer, farther-apart points")
        try:
            p = np.array(control_points, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError("trajectory.control_points: must be a list of [x, y] pairs of numbers") from None
        if p.ndim != 2 or p.shape[1] != 2:
            raise ConfigError(
                f"trajectory.control_points: must be a list of [x, y] pairs, shape (n+1, 2) (got shape {p.shape})")
        if len(p) < 2:
            raise ConfigError(f"trajectory.control_points: needs at least 2 points for a curve (got {len(p)})")
        if not np.all(np.isfinite(p)):
            bad = int(np.argwhere(~np.isfinite(p))[0][0])
            raise ConfigError(f"trajectory.control_points: point {bad} is not finite (got {p[bad].tolist()})")
        if np.abs(p).max() > MAX_COORDINATE:
            bad = int(np.argwhere(np.abs(p) > MAX_COORDINATE)[0][0])
            raise ConfigError(f"trajectory.control_points: point {bad} ({p[bad, 0]:.6g}, {p[bad, 1]:.6g}) is farther "
                              f"than {MAX_COORDINATE:g} m from the origin in x or y")
        self.control_points = p
        self.control_points.setflags(write=False)
        self._hodographs = {0: p}

    @property
    def degree(self) -> int:
        """The curve's degree n (number of control points minus one)."""
        return len(self.control_points) - 1

    def _hodograph(self, order: int) -> np.ndarray:
        """Control points of the order-th derivative curve (degree n - order), scaled exactly."""
        if order not in self._hodographs:
            prev = self._hodograph(order - 1)
            n = len(prev) - 1
            self._hodographs[order] = n * np.diff(prev, axis=0) if n >= 1 else np.zeros((0, 2))
        return self._hodographs[order]

    def point(self, u) -> np.ndarray:
        """Points P(u) in metres: ``(len(u), 2)`` for an array u, ``(2,)`` for a scalar."""
        uu, scalar = self._params(u)
        out = _de_casteljau(self.control_points, uu)
        return out[0] if scalar else out

    def derivative(self, u, order: int = 1) -> np.ndarray:
        """Exact d^order P / du^order (m per unit parameter^order), shaped like :meth:`point`."""
        if not (isinstance(order, int) and order >= 0):
            raise ValueError(f"order: must be an integer >= 0 (got {order!r})")
        uu, scalar = self._params(u)
        out = _de_casteljau(self._hodograph(order), uu)
        return out[0] if scalar else out

    def __repr__(self) -> str:
        return f"Bezier(degree={self.degree}, start={self.control_points[0].tolist()}, end={self.control_points[-1].tolist()})"


class PiecewiseBezier(Curve):
    """Cubic Bezier segments joined end to end; u in [0, 1] spreads evenly over the segments."""

    def __init__(self, segments):
        self.segments = [Bezier(s) for s in segments]
        self.n = len(self.segments)
        self.quadrature_pieces = 32 * self.n
        self.control_points = np.vstack([s.control_points[:-1] for s in self.segments]
                                        + [self.segments[-1].control_points[-1:]])

    def _split(self, u):
        uu, scalar = self._params(u)
        s = uu * self.n
        i = np.minimum(np.floor(s).astype(int), self.n - 1)
        return i, s - i, scalar

    def _eval(self, u, fn):
        i, f, scalar = self._split(u)
        out = np.empty((len(i), 2))
        for k in np.unique(i):
            m = i == k
            out[m] = np.atleast_2d(fn(self.segments[k], f[m]))
        return out[0] if scalar else out

    def point(self, u):
        return self._eval(u, lambda seg, f: seg.point(f))

    def derivative(self, u, order: int = 1):
        return self._eval(u, lambda seg, f: seg.derivative(f, order) * float(self.n) ** order)


def cubic_pieces(points, field: str = "trajectory.control_points") -> PiecewiseBezier:
    """The cubic Bezier pieces of 3k + 1 ``points`` (anchor, handle, handle, anchor, handle, ...): piece i
    is points[3i : 3i + 4], so consecutive pieces share their anchor."""
    p = np.asarray(Bezier(points).control_points)  # the same checks as one Bezier's points
    if len(p) < 4 or (len(p) - 1) % 3:
        raise ConfigError(f"{field}: bezier = \"cubic\" needs 3k + 1 points (anchor, two handles, anchor, ...; "
                          f"got {len(p)})")
    return PiecewiseBezier([p[i:i + 4] for i in range(0, len(p) - 1, 3)])
