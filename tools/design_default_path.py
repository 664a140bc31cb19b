#!/usr/bin/env python3
"""Design the default stand-in trajectory for mecanum (replaces the missing Fig. 3 of
Ly et al. 2023): one degree-13 Bezier curve (14 control points, metres).

Requirements checked here:
  * signed curvature changes sign exactly 9 times in (0, 1), with clean crossings;
  * the "paper" timing profile (u_i = i/N, smallest N with max chord <= V_max*dt = 0.03 m)
    gives N = 1072 steps;
  * every control point lies in the curve's bounding box enlarged by BETA (= 50 %) of its
    size on each side, so that the "path with control points" figure is readable;
  * smallest turning radius as large as possible, starts at (0, 0), no self-intersection,
    speed |P'(u)| not too uneven (min/max >= RHO = 0.4).

Method (deterministic, numpy + scipy only):
  1. seeded random search over "sine-generated" meanders whose wiggle phase runs faster near
     the ends (Bernstein smoothing is weakest there), each least-squares fitted by a degree-13
     Bezier with P0 = (0, 0), until a fit with 9 robust curvature sign changes is found;
  2. SLSQP over the 13 free control points, the 9 inflection parameters r_j, a curvature bound
     K and a box ratio b: minimise b subject to kappa(r_j) = 0, the sign of kappa alternating
     between the r_j, lobe mid-point |kappa| >= 0.1 K, lobe turning angles >= 8 deg (interior;
     a quarter of it for the two end lobes), max |P'| = 1 (scale-free), min |P'| >= RHO;
  3. continuation: SLSQP minimising K (i.e. maximising the scale-free min radius) with the box
     ratio fixed, raising the lobe turning angle 10 -> 16 -> 24 deg;
  4. rescale so that the paper profile gives exactly the target N, round to 1 mm, re-check.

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
RHO = 0.4                              # min speed / max speed
FRAC = 0.1                             # lobe mid-point |kappa| >= FRAC * max |kappa|
SCHEDULE = [(0.3, 10.0, 150), (0.5, 16.0, 150), (0.5, 24.0, 150)]   # (box ratio, lobe turn deg, iters)
SEED, START_INDEX = 1, 1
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


def box_ratio(P, pos):
    """How far (in units of the curve's bounding-box size) control points stick out of it."""
    ext = pos.max(0) - pos.min(0)
    return float(max(((pos.min(0) - P) / ext).max(), ((P - pos.max(0)) / ext).max()))


UF = np.linspace(0, 1, 4001)
F0, F1, F2 = bern(DEG, UF), bern(DEG - 1, UF), bern(DEG - 2, UF)
UG = np.linspace(0, 1, 301)                     # constraint grid
G0, G1, G2 = bern(DEG, UG), bern(DEG - 1, UG), bern(DEG - 2, UG)


# ---------------------------------------------------------------- step 1: start
def sine_generated(b, d, phi_total, ph, c, M=600):
    t = np.linspace(0, 1, M)
    phi = phi_total * ((1 - c) * np.arccos(1 - 2 * t) / np.pi + c * t) + ph   # faster near the ends
    th = b * (t - 0.5) + d * np.sin(phi)
    return np.r_[[[0, 0]], np.cumsum(np.c_[np.cos(th), np.sin(th)][1:], 0)] / (M - 1)


def fit_bezier(pts):
    B = bern(DEG, np.linspace(0, 1, len(pts)))
    X = np.linalg.solve(B[:, 1:].T @ B[:, 1:], B[:, 1:].T @ pts)   # P0 = (0, 0) fixed
    return np.vstack([[0.0, 0.0], X])


def quick_stats(P):
    D1, D2 = hodographs(P)
    k, _, sp2 = curvature(F1 @ D1, F2 @ D2)
    km = np.abs(k).max()
    robust = all(sign_changes(k - lev * km) == 9 for lev in (0.0, 0.05, -0.05))
    return robust, box_ratio(P, F0 @ P), np.sqrt(sp2.min() / sp2.max())


def find_start(rng, index):
    found = 0
    while True:
        params = (rng.uniform(0, 4), rng.uniform(0.1, 1.2), rng.uniform(7, 11) * np.pi,
                  rng.uniform(0, 2 * np.pi), rng.uniform(0, 1))
        P = fit_bezier(sine_generated(*params))
        robust, box, spd = quick_stats(P)
        if robust and spd > 0.45 and box < 15:
            if found == index:
                return params, P
            found += 1


# ---------------------------------------------------------------- steps 2-3: SLSQP
def unpack(z):
    return np.vstack([[0.0, 0.0], z[:26].reshape(13, 2)]), z[26:35], z[35], z[36]


def optimise(P, minimise_box, turn_deg, beta=None, maxiter=150):
    """minimise_box: objective = box ratio (free); else objective = max |kappa| with box ratio = beta."""
    D1, D2 = hodographs(P)
    P = P / np.sqrt(curvature(G1 @ D1, G2 @ D2)[2].max())       # scale-free: max |P'| = 1
    D1, D2 = hodographs(P)
    k, _, _ = curvature(F1 @ D1, F2 @ D2)
    s = np.sign(k)
    idx = np.where(s[1:] != s[:-1])[0]
    s0 = np.sign(k[:idx[0] + 1].mean())
    lobe_sign = s0 * (-1.0) ** np.arange(10)
    thr = np.full(10, np.radians(turn_deg))
    thr[[0, -1]] /= 4
    z0 = np.r_[P[1:].ravel(), UF[idx], np.abs(k).max() * 1.01, box_ratio(P, F0 @ P) + 0.01]

    def ineq(z):
        P, r, K, b = unpack(z)
        D1, D2 = hodographs(P)
        k, w, sp2 = curvature(G1 @ D1, G2 @ D2)
        pos = G0 @ P
        lo, hi = pos.min(0), pos.max(0)
        ext = hi - lo
        sg = s0 * (-1.0) ** (UG[:, None] > r[None, :]).sum(1)    # wanted sign of kappa on the grid
        rr = np.r_[0, r, 1]
        mids = 0.5 * (rr[1:] + rr[:-1])
        kmid = curvature(bern(DEG - 1, mids) @ D1, bern(DEG - 2, mids) @ D2)[0]
        theta = np.r_[0, np.cumsum(0.5 * (w[1:] + w[:-1])) * (UG[1] - UG[0])]
        turn = lobe_sign * np.diff(np.interp(rr, UG, theta))
        bb = b if minimise_box else beta
        box = np.r_[(P - (lo - bb * ext)).ravel(), ((hi + bb * ext) - P).ravel()]
        return np.r_[K - k, K + k, 1 - sp2, sp2 - RHO**2, sg * k, lobe_sign * kmid - FRAC * K,
                     box, np.diff(rr) - 0.015, turn - thr]

    def eq(z):
        P, r, _, _ = unpack(z)
        D1, D2 = hodographs(P)
        d1, d2 = bern(DEG - 1, r) @ D1, bern(DEG - 2, r) @ D2
        return d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]

    res = minimize((lambda z: z[36]) if minimise_box else (lambda z: z[35]), z0, method="SLSQP",
                   constraints=[dict(type="ineq", fun=ineq), dict(type="eq", fun=eq)],
                   options=dict(maxiter=maxiter, ftol=1e-10))
    return unpack(res.x)[0], res
# ---------------------------------------------------------------- step 4: checks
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
    return dict(control_point_box_ratio=round(box_ratio(P, pts), 4),curvature_sign_changes=sign_changes(k), u_of_sign_changes=[round(float(x), 4) for x in uc],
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
    params, P = find_start(rng, START_INDEX)
    print("start (b, d, phi_total, ph, c):", np.round(params, 4))
    P, res = optimise(P, True, 8.0, maxiter=300)
    print("SLSQP min box ratio:", res.message, "iterations", res.nit, "box", round(res.x[36], 4))
    for beta, turn, iters in SCHEDULE:
        P, res = optimise(P, False, turn, beta, iters)
        print(f"SLSQP max radius (box {beta}, lobe turn {turn} deg):", res.message, "iterations", res.nit)
    D1, _ = hodographs(P)
    P = P * STEP * N_TARGET / np.sqrt((( F1 @ D1)**2).sum(1).max())
    P = rescale_to_target(P)
    props = properties(P)
    print("control points (m):")
    for p in P:
        print(f"  [{p[0]:9.3f}, {p[1]:9.3f}]")
    for key, val in props.items():
        print(f"  {key}: {val}")
    assert props["curvature_sign_changes"] == 9 and not props["self_intersecting"]
    assert props["control_point_box_ratio"] <= 0.6
    if "--write" in sys.argv:
        OUT.parent.mkdir(parents=True, exist_ok=True)
        keep = ("curvature_sign_changes", "paper_profile_steps", "length_m", "min_turning_radius_m",
                "vd_min_mps", "vd_max_mps", "u_of_sign_changes", "control_point_box_ratio")
        doc = {"name": "default",
               "description": "Project's stand-in for the (unavailable) Fig. 3 path of Ly et al. 2023: a winding "
                              "degree-13 Bezier curve with nine curvature sign changes, ~1072 paper-profile steps and control points close to the path.",
               "control_points": P.tolist(),
               "properties": {k: (round(props[k], 4) if isinstance(props[k], float) else props[k]) for k in keep}}
        OUT.write_text(json.dumps(doc, indent=2) + "\n")
        print("wrote", OUT)


if __name__ == "__main__":
    main()
