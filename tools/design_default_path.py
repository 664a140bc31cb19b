#!/usr/bin/env python3
"""Design the default stand-in trajectory for mecanum (replaces the missing Fig. 3 of
Ly et al. 2023): one degree-13 Bezier curve (14 control points, metres).

Requirements checked here:
  * signed curvature changes sign exactly 9 times in (0, 1), with clean crossings;
  * the "paper" timing profile (u_i = i/N, smallest N with max chord <= V_max*dt = 0.03 m)
    gives N ~= 1072 steps;
  * smallest turning radius as large as possible, path inside ~10 m x 10 m, starts at (0, 0),
    no self-intersection, speed |P'(u)| not too uneven (min/max >= 0.5).

Method (deterministic, numpy + scipy only):
  1. seeded random search over "sine-generated" meanders (heading = b*t + w*sin(2*pi*m*t + phi)),
     each least-squares fitted by a degree-13 Bezier with P0 = (0, 0), until a fit with 9
     curvature sign changes is found;
  2. SLSQP: minimise the peak |curvature| over the control points, the 9 inflection parameters
     r_j and a box offset, subject to kappa(r_j) = 0, alternating lobe turning angles
     (>= 30 deg interior lobes, >= 10 deg end lobes), max speed <= 0.03*1072 (fixes the scale
     so that N ~= 1072), min speed >= 0.5 * max speed, and the curve inside a 10 m x 10 m box;
  3. rescale so that the paper profile gives exactly the target N, round to 1 mm, re-check.

Usage: python3 tools/design_default_path.py [--write]   (--write updates the JSON file)
"""
import json
import sys
from math import comb
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

DEG = 13
V_MAX, DT, N_TARGET = 0.3, 0.1, 1072
STEP = V_MAX * DT                      # 0.03 m
SMAX = STEP * N_TARGET                 # max |P'(u)| giving ~N_TARGET steps
BOX = 10.0                             # m
MIN_TURN = np.radians(30.0)            # interior lobes; end lobes get a third of it
SPEED_RATIO = 0.5
SEED = 0
OUT = Path(__file__).resolve().parents[1] / "src" / "mecanum" / "paths" / "default_path.json"


def bern(n, u):
    u = np.atleast_1d(np.asarray(u, float))[:, None]
    k = np.arange(n + 1)[None, :]
    c = np.array([comb(n, i) for i in range(n + 1)], float)[None, :]
    return c * u**k * (1 - u) ** (n - k)


def hodographs(P):
    D1 = DEG * np.diff(P, axis=0)
    D2 = (DEG - 1) * np.diff(D1, axis=0)
    return D1, D2


def curvature(d1, d2):
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    sp2 = (d1**2).sum(1)
    return cross / sp2**1.5, cross / sp2, sp2      # kappa, dtheta/du, |P'|^2


def sign_changes(k):
    s = np.sign(k)
    s = s[s != 0]
    return int(np.sum(s[1:] != s[:-1]))


# ---------------------------------------------------------------- step 1: start
def sine_generated(b, w, m, phi, M=400):
    t = np.linspace(0, 1, M)
    th = b * t + w * np.sin(2 * np.pi * m * t + phi)
    xy = np.cumsum(np.c_[np.cos(th), np.sin(th)], axis=0) / (M - 1)
    return xy - xy[0]


def fit_bezier(pts):
    B = bern(DEG, np.linspace(0, 1, len(pts)))
    X = np.linalg.lstsq(B[:, 1:], pts, rcond=None)[0]   # P0 = (0, 0) fixed
    return np.vstack([[0.0, 0.0], X])


def find_start(rng, uf):
    F1, F2 = bern(DEG - 1, uf), bern(DEG - 2, uf)
    while True:
        params = (rng.uniform(-8, 8), rng.uniform(0.3, 3.0), rng.uniform(3.5, 5.5), rng.uniform(0, 2 * np.pi))
        P = fit_bezier(sine_generated(*params))
        D1, D2 = hodographs(P)
        k, _, _ = curvature(F1 @ D1, F2 @ D2)
        km = np.abs(k).max()
        if all(sign_changes(k - lev) == 9 for lev in (0, 0.2 * km, -0.2 * km)):
            return params, P


# ---------------------------------------------------------------- step 2: SLSQP
def optimise(P, uf):
    uc = np.linspace(0, 1, 301)
    C0, C1, C2 = bern(DEG, uc), bern(DEG - 1, uc), bern(DEG - 2, uc)
    F1, F2 = bern(DEG - 1, uf), bern(DEG - 2, uf)
    D1, D2 = hodographs(P)
    k, _, sp2 = curvature(F1 @ D1, F2 @ D2)
    P = P * SMAX / np.sqrt(sp2.max())
    k = k * np.sqrt(sp2.max()) / SMAX
    s = np.sign(k)
    roots = uf[np.where(s[1:] != s[:-1])[0]]
    first_sign = np.sign(np.mean(k[uf < roots[0]]))
    lobe_sign = first_sign * np.array([(-1) ** j for j in range(10)])
    thr = np.full(10, MIN_TURN)
    thr[[0, -1]] = MIN_TURN / 3
    pos = C0 @ P

    def unpack(z):
        return np.vstack([[0.0, 0.0], z[:26].reshape(13, 2)]), np.sort(z[26:35]), z[35], z[36]

    def ineq(z):
        P, r, bx, by = unpack(z)
        D1, D2 = hodographs(P)
        pos = C0 @ P
        k, _, sp2 = curvature(C1 @ D1, C2 @ D2)
        _, w, _ = curvature(F1 @ D1, F2 @ D2)
        theta = np.r_[0, np.cumsum(0.5 * (w[1:] + w[:-1])) * (uf[1] - uf[0])]
        turn = lobe_sign * np.diff(np.interp(np.r_[0, r, 1], uf, theta))
        kb = z[37]
        return np.r_[kb - k, kb + k, SMAX**2 - sp2, sp2 - (SPEED_RATIO * SMAX) ** 2,
                     pos[:, 0] - bx, bx + BOX - pos[:, 0], pos[:, 1] - by, by + BOX - pos[:, 1],
                     turn - thr, np.diff(np.r_[0, r, 1]) - 0.04]

    def eq(z):
        P, r, _, _ = unpack(z)
        D1, D2 = hodographs(P)
        return curvature(bern(DEG - 1, r) @ D1, bern(DEG - 2, r) @ D2)[0]

    z0 = np.r_[P[1:].ravel(), roots, pos[:, 0].min() - 0.01, pos[:, 1].min() - 0.01, np.abs(k).max() * 1.01]
    res = minimize(lambda z: z[37], z0, method="SLSQP",
                   constraints=[dict(type="ineq", fun=ineq), dict(type="eq", fun=eq)],
                   options=dict(maxiter=400, ftol=1e-9))
    return unpack(res.x)[0], res


# ---------------------------------------------------------------- step 3: checks
def paper_steps(P, n_max=5000):
    """Smallest N with max_i |P(i/N) - P((i-1)/N)| <= STEP (linear scan from a safe lower bound)."""
    u = np.linspace(0, 1, 20001)
    pts = bern(DEG, u) @ P
    length = np.hypot(*np.diff(pts, axis=0).T).sum()
    for N in range(max(1, int(0.99 * length / STEP)), n_max):
        q = bern(DEG, np.linspace(0, 1, N + 1)) @ P
        seg = np.hypot(*np.diff(q, axis=0).T)
        if seg.max() <= STEP:
            return N, seg
    raise RuntimeError("no N found")


def self_intersects(pts):
    a, b = pts[:-1], pts[1:]
    d = b - a
    n = len(a)
    for i in range(n - 2):
        p, r = a[i], d[i]
        q, s = a[i + 2:], d[i + 2:]
        den = r[0] * s[:, 1] - r[1] * s[:, 0]
        qp = q - p
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (qp[:, 0] * s[:, 1] - qp[:, 1] * s[:, 0]) / den
            v = (qp[:, 0] * r[1] - qp[:, 1] * r[0]) / den
        if np.any((den != 0) & (t >= 0) & (t <= 1) & (v >= 0) & (v <= 1)):
            return True
    return False


def properties(P):
    u = np.linspace(0, 1, 20001)
    D1, D2 = hodographs(P)
    pts = bern(DEG, u) @ P
    k, _, sp2 = curvature(bern(DEG - 1, u) @ D1, bern(DEG - 2, u) @ D2)
    km = np.abs(k).max()
    s = np.sign(k)
    idx = np.where(s[1:] != s[:-1])[0]
    # refine crossings linearly; clean crossing = nonzero slope there
    uc = u[idx] - k[idx] * (u[idx + 1] - u[idx]) / (k[idx + 1] - k[idx])
    slopes = np.abs(np.diff(k)[idx] / (u[1] - u[0]))
    robust = {f"{lev:+.2f}*kmax": sign_changes(k - lev * km) for lev in (0.1, -0.1, 0.2, -0.2)}
    N, seg = paper_steps(P)
    ext = pts.max(0) - pts.min(0)
    return dict(curvature_sign_changes=sign_changes(k), u_of_sign_changes=[round(float(x), 4) for x in uc],
                min_crossing_slope=float(slopes.min()), level_crossings=robust,
                paper_profile_steps=N, length_m=float(np.hypot(*np.diff(pts, axis=0).T).sum()),
                min_turning_radius_m=float(1 / km), vd_min_mps=float(seg.min() / DT), vd_max_mps=float(seg.max() / DT),
                extent_m=[float(e) for e in ext], self_intersecting=self_intersects(pts[::10]))


def rescale_to_target(P):
    """Scale the curve (then round to 1 mm) so that the paper profile gives exactly N_TARGET steps."""
    lo, hi = 0.97, 1.03
    for _ in range(40):                      # bisection on the unrounded curve
        mid = 0.5 * (lo + hi)
        if paper_steps(P * mid)[0] >= N_TARGET:
            hi = mid
        else:
            lo = mid
    for scale in hi * (1 + 1e-4 * np.arange(0, 20)):   # nudge up until the rounded curve hits it
        Q = np.round(P * scale, 3)
        if paper_steps(Q)[0] == N_TARGET:
            return Q
    raise RuntimeError("could not hit the target step count after rounding")


def main():
    rng = np.random.default_rng(SEED)
    uf = np.linspace(0, 1, 2001)
    params, P = find_start(rng, uf)
    print("start (b, w, m, phi):", np.round(params, 4))
    P, res = optimise(P, uf)
    print("SLSQP:", res.message, "iterations", res.nit)
    P = rescale_to_target(P)
    props = properties(P)
    print("control points (m):")
    for p in P:
        print(f"  [{p[0]:9.3f}, {p[1]:9.3f}]")
    for key, val in props.items():
        print(f"  {key}: {val}")
    assert props["curvature_sign_changes"] == 9 and not props["self_intersecting"]
    if "--write" in sys.argv:
        OUT.parent.mkdir(parents=True, exist_ok=True)
        keep = ("curvature_sign_changes", "paper_profile_steps", "length_m", "min_turning_radius_m",
                "vd_min_mps", "vd_max_mps", "u_of_sign_changes")
        doc = {"name": "default",
               "description": "Project's stand-in for the (unavailable) Fig. 3 path of Ly et al. 2023: a winding "
                              "degree-13 Bezier curve with nine curvature sign changes and ~1072 paper-profile steps.",
               "control_points": P.tolist(),
               "properties": {k: (round(props[k], 4) if isinstance(props[k], float) else props[k]) for k in keep}}
        OUT.write_text(json.dumps(doc, indent=2) + "\n")
        print("wrote", OUT)


if __name__ == "__main__":
    main()
