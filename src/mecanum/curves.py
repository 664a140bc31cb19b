"""Planar curves over u in [0, 1]: the shared base class and analytic curves.

A curve provides ``point(u)`` and exact ``derivative(u, order)``; the base class derives
signed curvature, speed and arc length from them. :class:`~mecanum.bezier.Bezier` is one;
:class:`Circle` and :class:`Lemniscate` are analytic ones for the trajectory suite.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Curve", "Circle", "Lemniscate"]


class Curve:
    """Base class: subclasses implement ``point(u)`` and ``derivative(u, order)`` exactly."""

    #: Quadrature pieces for :meth:`length` (subclasses may raise it for wiggly curves).
    quadrature_pieces = 32

    @staticmethod
    def _params(u) -> tuple[np.ndarray, bool]:
        """Parameters as a flat float array, and whether a scalar was given; refuse outside [0, 1]."""
        arr = np.asarray(u, dtype=float)
        scalar = arr.ndim == 0
        arr = np.atleast_1d(arr).ravel()
        if not np.all(np.isfinite(arr)) or np.any(arr < 0.0) or np.any(arr > 1.0):
            raise ValueError("u: curve parameters must be finite and in [0, 1]")
        return arr, scalar

    def point(self, u):  # pragma: no cover - abstract
        raise NotImplementedError

    def derivative(self, u, order: int = 1):  # pragma: no cover - abstract
        raise NotImplementedError

    def curvature(self, u):
        """Signed curvature (1/m), positive when turning left (counter-clockwise).

        kappa = (x' y'' - y' x'') / (x'^2 + y'^2)^(3/2); exactly 0 where the curve is
        straight, NaN where the speed |P'(u)| is exactly zero (a cusp).
        """
        d1 = np.atleast_2d(self.derivative(u, 1))
        d2 = np.atleast_2d(self.derivative(u, 2))
        cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        speed2 = d1[:, 0] ** 2 + d1[:, 1] ** 2
        safe = np.where(speed2 > 0, speed2, 1.0)
        k = np.where(speed2 > 0, cross / safe**1.5, np.nan)
        return float(k[0]) if np.ndim(u) == 0 else k

    def speed(self, u):
        """|P'(u)|, metres per unit parameter."""
        d1 = np.atleast_2d(self.derivative(u, 1))
        s = np.hypot(d1[:, 0], d1[:, 1])
        return float(s[0]) if np.ndim(u) == 0 else s

    def length(self, u0: float = 0.0, u1: float = 1.0) -> float:
        """Arc length between u0 and u1 (m), composite 16-node Gauss-Legendre quadrature."""
        x, w = np.polynomial.legendre.leggauss(16)
        edges = np.linspace(u0, u1, self.quadrature_pieces + 1)
        half = 0.5 * np.diff(edges)
        mid = 0.5 * (edges[1:] + edges[:-1])
        nodes = (mid[:, None] + half[:, None] * x[None, :]).ravel()
        weights = (half[:, None] * w[None, :]).ravel()
        return float(np.sum(weights * self.speed(nodes)))

    def cumulative_length(self, u) -> np.ndarray:
        """Arc length from u = 0 to each of the (sorted) parameters ``u`` (m)."""
        uu, _ = self._params(u)
        x, w = np.polynomial.legendre.leggauss(8)
        a, b = np.concatenate(([0.0], uu[:-1])), uu
        half = 0.5 * (b - a)
        mid = 0.5 * (a + b)
        nodes = np.clip(mid[:, None] + half[:, None] * x[None, :], 0.0, 1.0)
        seg = np.sum(half[:, None] * w[None, :] * self.speed(nodes.ravel()).reshape(nodes.shape), axis=1)
        return np.cumsum(seg)


class Circle(Curve):
    """A circle of ``radius`` (m) centred so that it starts at ``start`` heading along +x.

    ``turns`` full turns counter-clockwise (negative: clockwise) as u goes 0 -> 1.
    """

    def __init__(self, radius: float = 1.0, turns: float = 1.0, start=(0.0, 0.0)):
        if not (math.isfinite(radius) and radius > 0):
            raise ValueError(f"radius: must be > 0 m (got {radius!r})")
        if not (math.isfinite(turns) and turns != 0):
            raise ValueError(f"turns: must be non-zero (got {turns!r})")
        self.radius, self.turns = float(radius), float(turns)
        self.start = np.asarray(start, dtype=float)

    def point(self, u):
        return self.derivative(u, 0)

    def derivative(self, u, order: int = 1):
        """Exact derivatives: x = x0 + R sin(th), y = y0 + s R (1 - cos th), th = 2 pi |turns| u."""
        uu, scalar = self._params(u)
        w = 2 * math.pi * abs(self.turns)
        sgn = math.copysign(1.0, self.turns)
        th = w * uu + order * math.pi / 2
        x = self.radius * w**order * np.sin(th)
        y = -sgn * self.radius * w**order * np.cos(th)
        if order == 0:
            x, y = x + self.start[0], y + sgn * self.radius + self.start[1]
        out = np.column_stack([x, y])
        return out[0] if scalar else out


class Lemniscate(Curve):
    """A figure-eight (lemniscate of Gerono) of half-width ``a`` (m), starting at the origin.

    x = a sin(2 pi u), y = (a/2) sin(4 pi u) ... drawn once as u goes 0 -> 1, crossing itself
    at the origin (the start) halfway.
    """

    def __init__(self, a: float = 1.5):
        if not (math.isfinite(a) and a > 0):
            raise ValueError(f"a: must be > 0 m (got {a!r})")
        self.a = float(a)

    def point(self, u):
        return self.derivative(u, 0)

    def derivative(self, u, order: int = 1):
        uu, scalar = self._params(u)
        w = 2 * math.pi
        x = self.a * w**order * np.sin(w * uu + order * math.pi / 2)
        y = 0.5 * self.a * (2 * w) ** order * np.sin(2 * w * uu + order * math.pi / 2)
        out = np.column_stack([x, y])
        return out[0] if scalar else out
