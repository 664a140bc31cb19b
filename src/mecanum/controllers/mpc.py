"""Linear time-varying MPC on the kinematic error model, one OSQP solve per control step.

Model (the same linearisation as :mod:`mecanum.controllers.pid`): the robot-frame error
e = [e_xR, e_yR, e_phi] and the correction u = [vx_d, vy_d, Omega_d] - q (q the commanded body
twist, (vx_d, vy_d, Omega_d) the desired one in the desired robot frame) obey, about the
desired motion, de/dt = A(t) e + u with
A(t) = [[0, Omega_d, -vy_d], [-Omega_d, 0, vx_d], [0, 0, 0]]. The -vy_d entry joins the
constraint matrix only when the trajectory has a sideways component (a tangent-heading
trajectory keeps the paper's sparsity pattern, and so its results). Discretised at dt (forward Euler,
docs/decisions.md#mpc-model): e_(j+1) = (I + dt A_j) e_j + dt u_j, A_j from the reference
sample k + j (the whole trajectory is read at reset; past its end the last sample holds).

QP over z = [e_1 .. e_H, u_0 .. u_(H-1)] (sparse form, 6H variables):

    minimise   sum_(j=1..H-1) e_j' Q e_j + w_T e_H' Q e_H + sum_(j=0..H-1) u_j' R u_j
    subject to e_1 - dt u_0 = (I + dt A_0) e_0,   e_(j+1) - (I + dt A_j) e_j - dt u_j = 0,
               J q_dR,j - w_max <= J u_j <= J q_dR,j + w_max     (|J q_j| <= w_max per wheel)

w_max is robot.max_wheel_speed when set, else ``mpc.max_wheel_speed``. The solver object is
set up once per run (in ``reset``, so two runs are bit-identical) and every step only updated
in place: the 3(H-1)
(or 4(H-1)) time-varying entries of the constraint matrix (``update(Ax=, Ax_idx=)``) and the bounds
(``update(l=, u=)``); P and q do not change. Each solve is warm-started from the previous
primal and dual solution shifted by one stage. The command is q_0 = q_dR,0 - u_0; should
the solver stop short (status not solved), the previous plan's next input is used, and the
final command is scaled (all wheels together, as the robot does) into the limit so OSQP's
tolerance never shows up as an over-limit wheel.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from mecanum.controllers.reference import tracking_errors
from mecanum.fields import check_field, spec

__all__ = ["MPCController", "import_osqp"]


@dataclass(frozen=True)
class MpcConfig:
    """``[mpc]``: linear time-varying MPC on the kinematic error model, solved by OSQP (extra `mpc`)."""

    horizon: int = spec(10, "int", "steps", "Prediction horizon H in control steps.", lo=1, hi=200)
    q: list = spec([10.0, 10.0, 1.0], "floats3", "1/m^2, 1/m^2, 1/rad^2",
                   "State weights on e_xR, e_yR, e_phi.", lo=0, hi=1e8)
    r: list = spec([0.1, 0.1, 0.02], "floats3", "s^2/m^2, s^2/m^2, s^2/rad^2",
                   "Input weights on the correction u = [vx_d, vy_d, Omega_d] - command.", lo=0, hi=1e8,
                   lo_open=True)
    terminal_weight: float = spec(5.0, "float", "-", "Terminal state weight as a multiple of q.", lo=0, hi=1e6)
    max_wheel_speed: float = spec(50.0, "float", "rad/s",
                                  "Wheel-speed constraint |J q| <= limit when robot.max_wheel_speed is unset "
                                  "(robot.max_wheel_speed wins when set).", lo=0, hi=1e4, lo_open=True)
    eps_abs: float = spec(1e-4, "float", "-", "OSQP absolute tolerance.", lo=0, hi=1, lo_open=True)
    eps_rel: float = spec(1e-4, "float", "-", "OSQP relative tolerance.", lo=0, hi=1, lo_open=True)
    max_iter: int = spec(400, "int", "-", "OSQP iteration limit per step.", lo=1, hi=1_000_000)
    warm_start: bool = spec(True, "bool", "-", "Warm-start each solve from the previous plan shifted by one step.")


def _seq(v):
    """A tuple or numpy array as a list, for :func:`mecanum.fields.check_field`; anything else as given."""
    return list(v) if isinstance(v, (list, tuple)) or hasattr(v, "tolist") else v


def import_osqp():
    """The ``osqp`` module, or a ConfigError saying how to install it."""
    from mecanum.errors import ConfigError
    try:
        import osqp
    except ImportError as exc:
        raise ConfigError("controller.type: 'mpc' needs the OSQP solver: pip install 'mecanum[mpc]' "
                          f"({exc})") from None
    return osqp


def _csc_position(m, row: int, col: int) -> int:
    """Index into ``m.data`` of entry (row, col) of a canonical CSC matrix."""
    start, end = m.indptr[col], m.indptr[col + 1]
    pos = start + int(np.searchsorted(m.indices[start:end], row))
    if pos >= end or m.indices[pos] != row:  # pragma: no cover - a programming error
        raise AssertionError(f"entry ({row}, {col}) not in the sparsity pattern")
    return pos


def _qp_matrices(H: int, q, r, wT: float, jac: np.ndarray, dt: float, lateral: bool):
    """The QP's fixed parts for horizon H, weights q, r, wT, the robot's J, dt and the lateral terms:
    (P, A with placeholders where the reference enters, the positions of those in A's data, the
    shifted-plan indices of the primal and dual solutions). Built once per key
    (:data:`_PATTERNS`), read only: each run's OSQP is set up from copies of the same numbers."""
    import scipy.sparse as sp

    nx = 3 * H  # states e_1..e_H, then inputs u_0..u_(H-1)
    n = 6 * H
    wq = np.tile(q, H)
    wq[-3:] *= wT
    P = sp.diags(np.concatenate([wq, np.tile(r, H)])).tocsc()
    rows, cols, vals = [], [], []

    def put(row, col, v):
        rows.append(row), cols.append(col), vals.append(v)

    for j in range(H):
        for i in range(3):
            put(3 * j + i, 3 * j + i, 1.0)  # e_(j+1)
            put(3 * j + i, nx + 3 * j + i, -dt)  # -dt u_j
        if j >= 1:  # -(I + dt A_j) e_j; the A_j entries get placeholders so they stay in the pattern
            c0 = 3 * (j - 1)
            for i in range(3):
                put(3 * j + i, c0 + i, -1.0)
            put(3 * j, c0 + 1, 1.0)
            if lateral:
                put(3 * j, c0 + 2, 1.0)
            put(3 * j + 1, c0, 1.0)
            put(3 * j + 1, c0 + 2, 1.0)
    for j in range(H):  # J u_j
        for w in range(4):
            for i in range(3):
                if jac[w, i] != 0.0:
                    put(3 * H + 4 * j + w, nx + 3 * j + i, float(jac[w, i]))
    A = sp.coo_matrix((vals, (rows, cols)), shape=(7 * H, n)).tocsc()
    A.sum_duplicates()
    A.sort_indices()
    idx = []
    for j in range(1, H):
        c0 = 3 * (j - 1)
        idx += [_csc_position(A, 3 * j, c0 + 1), _csc_position(A, 3 * j + 1, c0),
                _csc_position(A, 3 * j + 1, c0 + 2)]
        if lateral:
            idx.append(_csc_position(A, 3 * j, c0 + 2))
    # the previous plan shifted by one stage, as indices (one gather per step instead of a concatenation):
    # states e_2..e_H, e_H again; inputs u_1..u_(H-1), u_(H-1) again; the duals alike (4 wheels a stage)
    x, y = np.arange(n), np.arange(7 * H)
    shift_x = np.concatenate([x[3:3 * H], x[3 * H - 3:3 * H], x[3 * H + 3:], x[-3:]])
    shift_y = np.concatenate([y[3:3 * H], y[3 * H - 3:3 * H], y[3 * H + 4:], y[-4:]])
    parts = (np.asarray(idx, dtype=np.int64), shift_x, shift_y)
    for v in parts:
        v.setflags(write=False)
    return (P, A, *parts)


#: :func:`_qp_matrices` by (H, q, r, wT, J, dt, lateral): a bench builds the same QP for every run of a controller.
_PATTERNS: dict = {}

#: OSQP's default algebra module (found once: ``osqp.default_algebra`` tries to import the absent CUDA and
#: MKL back ends, ~0.2 ms a call), its int width, and its CSC copies of the :data:`_PATTERNS` matrices.
_EXT: dict = {}
_EXT_METHODS = ("solve", "update_data_vec", "update_data_mat", "info", "solution", "warm_start")


def _extension_solver(osqp, key, P, A, settings: dict):
    """OSQP's extension solver for min z'Pz/2 s.t. -1 <= Az <= 1 (q = 0) set up with the arguments
    ``osqp.OSQP().setup(P, q, A, l, u, **settings)`` hands it: P upper triangular and A with sorted indices as
    float64 CSC (setup would leave them as they are), OSQP's default settings with ``settings``' fields set
    (all plain fields: setup sets them the same way); None when this OSQP lacks the parts (then the wrapper)."""
    if "ext" not in _EXT:
        find = getattr(getattr(osqp, "interface", None), "default_algebra_module", None)
        ext = find() if find is not None else None
        ok = all(hasattr(getattr(ext, "OSQPSolver", None), a) for a in _EXT_METHODS) and \
            getattr(ext, "OSQP_USE_FLOAT", 1) == 0 and hasattr(osqp.OSQP, "raises_error")
        _EXT.update(ext=ext if ok else None, long=getattr(ext, "OSQP_USE_LONG", 0) == 1, csc={})
    ext = _EXT["ext"]
    if ext is None or not all(hasattr(ext.OSQPSettings, k) for k in settings):
        return None
    if key not in _EXT["csc"]:
        import scipy.sparse as sp

        if not (P.dtype == A.dtype == np.float64 and P.has_sorted_indices and A.has_sorted_indices
                and sp.tril(P, -1).nnz == 0):  # pragma: no cover - _qp_matrices builds them so
            raise AssertionError("the MPC's P and A are not as OSQP's setup would pass them")
        if len(_EXT["csc"]) >= 64:
            _EXT["csc"].clear()
        _EXT["csc"][key] = (ext.CSC(P), ext.CSC(A))  # read only: osqp_setup copies the matrices
    Pc, Ac = _EXT["csc"][key]
    m, n = A.shape
    return osqp.OSQP.raises_error(ext.OSQPSolver, Pc, np.zeros(n), Ac, -np.ones(m), np.ones(m), m, n,
                                  _extension_settings(ext, settings))


def _extension_settings(ext, settings: dict):
    """OSQP's default settings with ``settings``' fields set, as ``OSQP.setup`` makes them (plain fields only)."""
    st = ext.OSQPSettings()
    ext.osqp_set_default_settings(st)
    for name, value in settings.items():
        setattr(st, name, value)
    return st


#: :func:`_reference_rows` by (H, dt, limit, J, N + 1, the trajectory's vx, vy, omega bytes), for trajectories of
#: up to 20,000 / H steps; read only (each run copies l and u, which its commands write).
_ROWS: dict = {}


def _reference_rows(H: int, vx, vy, om, n: int, jac, dt: float, limit: float, lateral: bool) -> tuple:
    """What the QP's data take from the reference at each of the ``n`` steps k, one row per step: (A's
    time-varying entries [-dt W_j, dt W_j, -dt V_j (, dt vy_j)] for j = 1..H-1; l and u, zero in the equality
    rows and J q_dR -/+ limit in the wheel rows; dt V_k, dt vy_k, dt W_k as lists of floats,
    docs/decisions.md#mpc-per-step). Samples past the trajectory's end hold its last. Read-only arrays."""
    v = np.concatenate([vx, np.full(H, vx[-1])])
    vy = np.concatenate([vy, np.full(H, vy[-1])])
    w = np.concatenate([om, np.full(H, om[-1])])
    dv, dvy, dw = dt * v, dt * vy, dt * w
    win = np.arange(n)[:, None] + np.arange(H)[None, :]  # sample k + j
    m = 4 if lateral else 3  # the time-varying entries per stage, in the order of the A indices
    ax = np.empty((n, m * (H - 1)))
    ax[:, 0::m] = -dw[win[:, 1:]]
    ax[:, 1::m] = dw[win[:, 1:]]
    ax[:, 2::m] = -dv[win[:, 1:]]
    if lateral:
        ax[:, 3::m] = dvy[win[:, 1:]]
    jq = v[:, None] * jac[:, 0] + w[:, None] * jac[:, 2]  # J q_dR at every sample, (N+1+H, 4)
    if lateral:
        jq = jq + vy[:, None] * jac[:, 1]
    jq = jq[win].reshape(n, 4 * H)  # the wheel rows' J q_dR, stage by stage
    lo, hi = np.zeros((n, 7 * H)), np.zeros((n, 7 * H))  # the equality rows 0
    lo[:, 3 * H:] = jq - limit
    hi[:, 3 * H:] = jq + limit
    for a in (ax, lo, hi):
        a.setflags(write=False)
    return ax, lo, hi, dv.tolist(), dvy.tolist(), dw.tolist()


def _mecanum_pattern(jf: tuple) -> tuple | None:
    """(a, b) when J's 12 entries ``jf`` (row-major) are [[a, -a, -b], [a, a, b], [a, a, -b], [a, -a, b]] bit for
    bit (``Robot.jacobian``: [[1, -1, -l], ...] / r, and (-x) / r = -(x / r) exactly), else None."""
    a, b = jf[0], jf[5]
    want = (a, -a, -b, a, a, b, a, a, -b, a, -a, b)
    return (a, b) if struct.pack("12d", *jf) == struct.pack("12d", *want) else None


class MPCController:
    """LTV-MPC tracking controller (module docstring).

    Parameters
    ----------
    horizon : int
        Prediction horizon H (steps).
    q : 3 floats
        State weights on e_xR, e_yR (1/m^2) and e_phi (1/rad^2).
    r : 3 floats
        Input weights on the correction u (s^2/m^2, s^2/m^2, s^2/rad^2), all > 0.
    terminal_weight : float
        Weight of the last predicted state as a multiple of q.
    max_wheel_speed : float
        Wheel-speed limit (rad/s) used when the robot has none.
    eps_abs, eps_rel, max_iter : OSQP tolerances and iteration limit.
    warm_start : bool
        Warm-start every solve from the shifted previous solution.
    """

    name = "mpc"
    log_columns = ("qp_status", "qp_iter", "qp_fallback", "qp_peak_wheel")

    def __init__(self, horizon=10, q=(10.0, 10.0, 1.0), r=(0.1, 0.1, 0.02), terminal_weight=5.0,
                 max_wheel_speed=50.0, eps_abs=1e-4, eps_rel=1e-4, max_iter=400, warm_start=True):

        horizon, terminal_weight = check_field(MpcConfig, "mpc.horizon", horizon), check_field(MpcConfig, "mpc.terminal_weight", terminal_weight)
        q, r = check_field(MpcConfig, "mpc.q", _seq(q)), check_field(MpcConfig, "mpc.r", _seq(r))
        max_wheel_speed = check_field(MpcConfig, "mpc.max_wheel_speed", max_wheel_speed)
        eps_abs, eps_rel = check_field(MpcConfig, "mpc.eps_abs", eps_abs), check_field(MpcConfig, "mpc.eps_rel", eps_rel)
        max_iter, warm_start = check_field(MpcConfig, "mpc.max_iter", max_iter), check_field(MpcConfig, "mpc.warm_start", warm_start)
        self.osqp = import_osqp()
        self.H = int(horizon)
        self.q = np.asarray(q, dtype=float)
        self.r = np.asarray(r, dtype=float)
        self.wT = float(terminal_weight)
        self.default_limit = float(max_wheel_speed)
        self.eps_abs, self.eps_rel, self.max_iter = float(eps_abs), float(eps_rel), int(max_iter)
        self.warm = bool(warm_start)
        self.fast = True  # False: go through OSQP's public Python API only (for comparison; read at reset)
        self.prob = None
        self.builds = 0  # how many times the QP was set up: once per run (reset), never per step
        self.fallbacks = 0
        self._last = (0.0, 0.0, 0.0, 0.0)

    # --- the QP, built once -------------------------------------------------------------
    def _settings(self) -> dict:
        # termination checked every 5 iterations (OSQP's default 25 is most of a warm-started solve)
        return {"verbose": False, "eps_abs": self.eps_abs, "eps_rel": self.eps_rel, "max_iter": self.max_iter,
                "check_termination": 5, "warm_starting": self.warm, "polishing": False}

    def _build(self, jac: np.ndarray, dt: float, limit: float, lateral: bool = False) -> None:
        key = (self.H, self.q.tobytes(), self.r.tobytes(), self.wT, jac.shape, jac.tobytes(), dt, lateral)
        if key not in _PATTERNS:  # the same matrices for every run of this robot, dt and horizon
            if len(_PATTERNS) >= 64:
                _PATTERNS.clear()
            _PATTERNS[key] = _qp_matrices(self.H, self.q, self.r, self.wT, jac, dt, lateral)
        P, A, self._ax_idx, self._shift_x, self._shift_y = _PATTERNS[key]
        H, n = self.H, 6 * self.H
        # OSQP's Python wrapper spends ~30 us per step building result namespaces and caches for
        # derivatives, and ~0.8 ms per setup; its extension's solver does the same work without them
        # (docs/decisions.md#mpc-fast-path): set up directly when ``fast``, the public API otherwise.
        self.prob = raw = _extension_solver(self.osqp, key, P, A, self._settings()) if self.fast else None
        if raw is None:
            self.prob = self.osqp.OSQP()
            self.prob.setup(P.copy(), np.zeros(n), A.copy(), -np.ones(7 * H), np.ones(7 * H), **self._settings())
        self._raw = raw
        self._info = raw.info if raw is not None else None  # the solver's live info struct (keeps it alive)
        self._sol = raw.solution if raw is not None else None  # and its solution struct (x, y: copies when read)
        # the indices as the extension's OSQPInt (int32 unless built with OSQP_USE_LONG): no conversion per call
        self._ax_idx32 = self._ax_idx.astype(np.int64 if _EXT.get("long") else np.int32)
        self._has_ax = bool(self._ax_idx.size)
        self._u_slice = slice(3 * H, 3 * H + 3)  # u_0 in z
        self._ok = {1, 2}  # OSQP_SOLVED, OSQP_SOLVED_INACCURATE
        self.builds += 1

    def reset(self, trajectory, robot) -> None:
        """Set the QP up for this robot, dt and limit; read the trajectory's body twist (vx_d, vy_d, Omega_d)."""
        jac = robot.jacobian()
        dt = float(trajectory.dt)
        limit = float(robot.max_wheel_speed) if robot.max_wheel_speed is not None else self.default_limit
        lateral = bool(np.any(trajectory.vy != 0.0))
        self._build(jac, dt, limit, lateral)  # once per run: every step only updates it (runs stay reproducible)
        self.dt, self.limit, self.jac = dt, limit, jac
        self._jflat = tuple(float(v) for v in jac.ravel())  # J's 4 x 3 entries as floats for the per-step check
        if len(self._jflat) != 12:  # pragma: no cover - the QP's wheel rows are built for four wheels
            raise AssertionError(f"the MPC needs a 4 x 3 wheel Jacobian (got {jac.shape})")
        self._jab = _mecanum_pattern(self._jflat)
        H = self.H
        vx, vy, om = (np.asarray(a) for a in (trajectory.vx, trajectory.vy, trajectory.omega))
        key = (H, dt, limit, jac.tobytes(), len(trajectory.v), vx.dtype.str, vx.tobytes(), vy.dtype.str,
               vy.tobytes(), om.dtype.str, om.tobytes())
        rows = _ROWS.get(key)  # the same rows for every run of this trajectory, robot, dt and limit
        if rows is None:
            rows = _reference_rows(H, vx, vy, om, len(trajectory.v), jac, dt, limit, lateral)
            if len(trajectory.v) * H <= 20_000:  # kept for the next runs (the bench's scenarios); up to ~2.5 MB each
                if len(_ROWS) >= 8:
                    _ROWS.clear()
                _ROWS[key] = rows
        self._ax_rows, lo, hi, self._dv_k, self._dvy_k, self._dw_k = rows
        # command writes the initial state into rows k of l and u in place: this run's own copies
        self._lo_rows, self._hi_rows = lo.copy(), hi.copy()
        self._row = 7 * H  # the rows' memory as flat doubles (the same numbers lo[j] = v writes)
        self._lo_mem = memoryview(self._lo_rows).cast("B").cast("d")
        self._hi_mem = memoryview(self._hi_rows).cast("B").cast("d")
        self._x = None  # previous primal and dual solution
        self._y = None
        self.fallbacks = 0
        self._last = (0.0, 0.0, 0.0, 0.0)
        self._step = None

    # --- one step -----------------------------------------------------------------------
    def command(self, k, t, pose, ref):
        """Body twist (m/s, m/s, rad/s): q_dR - u_0 of the QP at the measured pose."""
        _, _, e2, e0, e1 = tracking_errors(pose, ref)
        vxd, vyd, omd = ref[3], ref[4], ref[5]
        dv, dvy, dw = self._dv_k[k], self._dvy_k[k], self._dw_k[k]
        b0 = e0 + dw * e1  # (I + dt A_0) e_0
        if dvy != 0.0:
            b0 -= dvy * e2
        b1 = e1 - dw * e0 + dv * e2
        i = k * self._row  # entries 0..2 of rows k of l and u, through the rows' memory (as lo[0] = b0)
        lm, hm = self._lo_mem, self._hi_mem
        lm[i] = hm[i] = b0
        lm[i + 1] = hm[i + 1] = b1
        lm[i + 2] = hm[i + 2] = e2
        lo, hi = self._lo_rows[k], self._hi_rows[k]
        raw = self._raw  # None: through the wrapper, self.prob
        prob = raw if raw is not None else self.prob
        if raw is not None:
            raw.update_data_vec(None, lo, hi)
            if self._has_ax:  # [-dt W_j, dt W_j, -dt V_j (, dt vy_j)] for j = 1..H-1
                raw.update_data_mat(None, None, self._ax_rows[k], self._ax_idx32)
        elif self._has_ax:
            prob.update(Ax=self._ax_rows[k], Ax_idx=self._ax_idx, l=lo, u=hi)
        else:
            prob.update(l=lo, u=hi)
        xp = self._x
        if xp is not None:  # the previous plan shifted by one stage
            xs, ys = xp[self._shift_x], self._y[self._shift_y]
            if self.warm:
                prob.warm_start(xs, ys)
        if raw is not None:
            raw.solve()
            info, sol = self._info, self._sol  # the solver's own info and solution structs (read live)
            status = info.status_val  # (an int)
        else:
            sol = self.prob.solve(raise_error=False)
            info = sol.info
            status = int(info.status_val)
        fallback = 0
        if status in self._ok:  # the extension's solution.x and .y are fresh copies of OSQP's arrays
            xp, self._y = (sol.x, sol.y) if raw is not None else (np.array(sol.x), np.array(sol.y))
            self._x = xp
            u0, u1, u2 = xp[self._u_slice].tolist()
        elif xp is not None:  # the previous plan's next input; the plan moves on a stage
            u0, u1, u2 = xs[self._u_slice].tolist()
            self._x, self._y = xs, ys
            fallback = 1
        else:
            u0 = u1 = u2 = 0.0
            fallback = 1
        self.fallbacks += fallback
        vx, vy, om = vxd - u0, vyd - u1, omd - u2
        # max keeps its first argument unless a later one is greater: the largest |wheel| or 0.0 (NaN skipped)
        ab = self._jab
        if ab is not None:  # J = [[a, -a, -b], [a, a, b], [a, a, -b], [a, -a, b]]: J's products, each once
            p, q, r = ab[0] * vx, ab[0] * vy, ab[1] * om  # (-a) v = -(a v), x + (-y) = x - y: the same doubles
            m, n = p - q, p + q
            peak = max(0.0, abs(m - r), abs(n + r), abs(n - r), abs(m + r))
        else:
            j00, j01, j02, j10, j11, j12, j20, j21, j22, j30, j31, j32 = self._jflat
            peak = max(0.0, abs(j00 * vx + j01 * vy + j02 * om), abs(j10 * vx + j11 * vy + j12 * om),
                       abs(j20 * vx + j21 * vy + j22 * om), abs(j30 * vx + j31 * vy + j32 * om))
        if peak > self.limit:
            s = self.limit / peak
            vx, vy, om = vx * s, vy * s, om * s
        self._last, self._step = None, (status, info, fallback, peak)  # log_values() makes the row
        return vx, vy, om

    def log_values(self) -> tuple:
        """(qp_status, qp_iter, qp_fallback, qp_peak_wheel) of the last command; made on first request (the
        iteration count read from the solve's info, which only the next command's solve changes)."""
        row = self._last
        if row is None:
            status, info, fallback, peak = self._step
            row = self._last = (float(status), float(info.iter), float(fallback), peak)
        return row


def from_config(cfg):
    m = cfg.mpc
    return MPCController(m.horizon, m.q, m.r, m.terminal_weight, m.max_wheel_speed, m.eps_abs, m.eps_rel,
                         m.max_iter, m.warm_start)
