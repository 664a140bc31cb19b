"""The closed loop of :mod:`mecanum.simulate` over B rollouts at once, as numpy arrays ``(B, ...)``.

Every rollout shares the trajectory, the controller's robot model, the controller type
(``nn``, ``reference`` or ``feedforward``), the gain-schedule kind, the network's shape,
input frame, order and guard, and the integrator. Per rollout (arrays of length B):
initial pose, measurement noise and its seed, the true wheel radii (a mismatch the
controller does not know of), the schedule's gains, the learning rate, the initial
weights and the guard's bound.

Each rollout does exactly the arithmetic of the single-robot loop, in the same order
(:class:`~mecanum.simulate.Simulation` with :class:`~mecanum.plants.kinematic.KinematicPlant`
and the controllers of :mod:`mecanum.controllers`), so it agrees with it to rounding of the
transcendental functions (numpy's sin/cos/exp against Python's math; tested to 1e-12).
Elementwise arithmetic makes each rollout independent of the others: its result does not
depend on which batch or chunk it ran in (docs/decisions.md#batch-independence).

A rollout whose network diverges (guard ``stop``) or whose measured pose turns non-finite
is marked failed with the step, the way the single loop raises at that step; the others
go on. Summary metrics are accumulated step by step and finished by
:func:`mecanum.metrics.metrics_from_sums` (the definitions :func:`mecanum.metrics.tracking_metrics`
shares), so no per-step log is kept unless asked for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import ConfigError, ControllerConfig, NetworkConfig, SimulationConfig
from .controllers.network import param_names
from .metrics import metrics_from_sums
from .simulate import BASE_COLUMNS, Result

__all__ = ["BatchSimulation", "BatchResult", "Perturbation", "STATUS", "wrap_angle_like_scalar",
           "batch_from_configs", "single_rollout", "rollout_arrays"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_FOUR_PI = 4.0 * math.pi
#: Status codes of a rollout: finished, network diverged (guard "stop"), measured pose non-finite.
STATUS = ("ok", "diverged", "pose_error")
_PLANT_COLUMNS = ("w_fl_act", "w_fr_act", "w_rl_act", "w_rr_act")
# BatchSimulation's defaults are the config table's (never repeated literals), so a bare
# BatchSimulation(traj, robot, B) runs the same loop as the default configuration.
_CTL, _NET, _SIM = ControllerConfig(), NetworkConfig(), SimulationConfig()


def wrap_angle_like_scalar(a: np.ndarray) -> np.ndarray:
    """Wrap angles to (-pi, pi] with exactly the results of :func:`mecanum.geometry.wrap_angle_scalar`.

    (:func:`mecanum.geometry.wrap_angle` uses ``np.mod`` and may differ from the scalar
    twin in the last bit; the batch loop must match the scalar loop.) ``fmod(y, 2 pi)`` is
    slow in numpy; for |y| < 4 pi it equals y, y - 2 pi or y + 2 pi, each subtraction
    exact (Sterbenz), which is what is computed here; larger inputs use ``np.fmod``.
    """
    y = np.asarray(a, dtype=float) + _PI
    if not y.size:
        return y
    lo, hi = y.min(), y.max()
    # Branch-free selects: w - 2 pi * (mask) subtracts exactly 2 pi or exactly 0.0 (np.where
    # is several times slower on unpredictable masks).
    if -_FOUR_PI < lo and hi < _FOUR_PI:  # (NaN fails both tests and takes np.fmod)
        w = y
        if hi >= _TWO_PI:
            w = w - _TWO_PI * (w >= _TWO_PI)
        if lo <= -_TWO_PI:
            w = w + _TWO_PI * (w <= -_TWO_PI)
        if lo < 0.0:
            w = w + _TWO_PI * (w < 0.0)
    else:
        w = np.fmod(y, _TWO_PI)
        w = w + _TWO_PI * (w < 0.0)
    w = w - _PI
    m = w.min()
    if m <= -_PI or m != m:
        w = w + _TWO_PI * (w <= -_PI)
    return w


@dataclass(frozen=True)
class Perturbation:
    """What a rollout's world does differently from its configuration (sweep parameters ``perturb.*``).

    offset : (dx, dy, dphi)
        Added to the start pose (m, m, rad): the configured ``simulation.initial_pose``,
        else the trajectory's first sample.
    noise : (sigma_xy, sigma_phi) or None
        Gaussian measurement noise (m, rad) from the rollout's ``simulation.seed``;
        None (or both zero) means none (docs/decisions.md#zero-noise).
    radius_error : 4 floats
        Relative error of each true wheel radius (FL, FR, RL, RR): r_i = r (1 + e_i).
    """

    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    noise: tuple[float, float] | None = None
    radius_error: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)

    @property
    def noisy(self) -> bool:
        return self.noise is not None and (self.noise[0] != 0.0 or self.noise[1] != 0.0)


class BatchResult:
    """What a batch run returns.

    ``metrics``: dict of arrays of length B, keyed as :func:`mecanum.metrics.tracking_metrics`
    (NaN for a failed rollout); ``status``: array of codes into :data:`STATUS`; ``fail_step``:
    the control step a rollout failed at (-1 if it did not); ``messages``: one line per
    failed rollout (None otherwise); ``results``: per-rollout :class:`~mecanum.simulate.Result`
    logs when asked for (rows up to the failure), else None; ``final_pose`` (B, 3).
    """

    def __init__(self, metrics, status, fail_step, messages, final_pose, results=None):
        self.metrics = metrics
        self.status = status
        self.fail_step = fail_step
        self.messages = messages
        self.final_pose = final_pose
        self.results = results

    def __len__(self) -> int:
        return len(self.status)

    def status_names(self) -> list[str]:
        return [STATUS[s] for s in self.status]

    def rows(self) -> list[dict]:
        """One flat dict per rollout: status, fail_step, then every metric (plain floats/ints)."""
        out = []
        keys = list(self.metrics)
        for i in range(len(self)):
            row = {"status": STATUS[int(self.status[i])], "fail_step": int(self.fail_step[i])}
            for k in keys:
                v = self.metrics[k][i]
                row[k] = int(v) if k in ("steps", "guard_events", "pose_faults") and np.isfinite(v) else float(v)
            out.append(row)
        return out


def _as_rows(value, b: int, width: int, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 1 and width > 0 and a.shape == (width,):
        a = np.broadcast_to(a, (b, width))
    if width == 0:
        a = np.broadcast_to(a, (b,)) if a.ndim == 0 else a
        if a.shape != (b,):
            raise ValueError(f"batch: {name} must be a scalar or have shape ({b},) (got {a.shape})")
    elif a.shape != (b, width):
        raise ValueError(f"batch: {name} must have shape ({width},) or ({b}, {width}) (got {a.shape})")
    return np.array(a, dtype=float)  # own, contiguous copy


class BatchSimulation:
    """B rollouts of one trajectory, advanced together.

    Every default is the configuration table's (:class:`~mecanum.config.ControllerConfig`,
    :class:`~mecanum.config.NetworkConfig`, :class:`~mecanum.config.SimulationConfig`).

    Parameters
    ----------
    trajectory : Trajectory
        Shared reference (N control steps).
    robot : Robot
        The controller's robot model (IK and saturation), shared.
    batch : int
        Number of rollouts B.
    controller : {"nn", "reference", "feedforward"}
    schedule : {"constant", "error", "speed"}
        Gain schedule of the reference law (the supervisor for ``nn``).
    a, b : (3,) or (B, 3)
        Base gains and error slopes (1/s, ...), see :mod:`mecanum.controllers.reference`.
    c_v, c_w : scalar or (B,)
        Speed-schedule coefficients.
    hidden : int
        Hidden neurons of the network.
    params : (P,) or (B, P) or None
        Initial flat network parameters per rollout (``weights.csv`` order); None = zeros.
    learning_rate, weight_bound, output_bound : scalar or (B,)
    input_frame, order, guard : as :class:`~mecanum.controllers.neural.NeuralController`.
    initial_pose : (3,) or (B, 3) or None
        Start poses (m, m, rad); None = the trajectory's first sample.
    noise : (2,) or (B, 2) or None
        (sigma_xy, sigma_phi) per rollout; rows with both zero get no noise at all.
    seeds : int or (B,) ints
        Seed of each rollout's noise generator (``numpy.random.default_rng(seed)``, the
        single loop's ``Simulation.run(seed)``).
    wheel_radii : (4,) or (B, 4) or None
        True wheel radii (m, FL, FR, RL, RR); None = the robot's.
    max_pose_jump : scalar or (B,)
        A measured position farther than this (m) from the previous one stops the rollout
        (``pose_error``), as the single loop's ``on_bad_pose = "stop"``.
    integrator : {"exact", "euler"}
    exact_exp : bool
        Compute the sigmoid's exp with Python's ``math.exp`` (as the single loop does) instead
        of ``np.exp``, which differs from it in the last bit for a few per cent of inputs.
        Then every logged value is bit-identical to the single loop's, at several times the
        cost; meant for small reruns (docs/decisions.md#exact-exp).
    """

    def __init__(self, trajectory, robot, batch: int, controller: str = _CTL.type, schedule: str = _CTL.schedule,
                 a=tuple(_CTL.a), b=tuple(_CTL.b), c_v=_CTL.c_v, c_w=_CTL.c_w, hidden: int = _NET.hidden,
                 params=None, learning_rate=_NET.learning_rate, input_frame: str = _NET.input_frame,
                 order: str = _NET.order, guard: str = _NET.guard, weight_bound=_NET.weight_bound,
                 output_bound=_NET.output_bound, initial_pose=None, noise=None, seeds=_SIM.seed, wheel_radii=None,
                 max_pose_jump=_SIM.max_pose_jump, integrator: str = _SIM.integrator, exact_exp: bool = False):
        B = int(batch)
        if B < 1:
            raise ConfigError(f"batch: needs at least one rollout (got {batch})")
        if controller not in ("nn", "reference", "feedforward"):
            raise ConfigError(f"controller.type: the batch simulator runs nn, reference or feedforward "
                              f"(got {controller!r})")
        if schedule not in ("constant", "error", "speed"):
            raise ConfigError(f"controller.schedule: must be one of constant, error, speed (got {schedule!r})")
        if integrator not in ("exact", "euler"):
            raise ConfigError(f"simulation.integrator: must be exact or euler (got {integrator!r})")
        self.trajectory = trajectory
        self.robot = robot
        self.B = B
        self.controller = controller
        self.schedule = schedule
        self.a = _as_rows(a, B, 3, "a")
        self.b = _as_rows(b, B, 3, "b")
        self.c_v = _as_rows(c_v, B, 0, "c_v")
        self.c_w = _as_rows(c_w, B, 0, "c_w")
        self.hidden = h = int(hidden)
        n_par = 7 * h + 3
        self.params = np.zeros((B, n_par)) if params is None else _as_rows(params, B, n_par, "params")
        self.learning_rate = _as_rows(learning_rate, B, 0, "learning_rate")
        self.weight_bound = _as_rows(weight_bound, B, 0, "weight_bound")
        self.output_bound = _as_rows(output_bound, B, 0, "output_bound")
        self.world_input = input_frame == "world"
        self.learn_first = order == "learn-then-act"
        self.fallback = guard == "fallback"
        r0 = (trajectory.x[0], trajectory.y[0], trajectory.phi[0])
        self.initial_pose = _as_rows(r0 if initial_pose is None else initial_pose, B, 3, "initial_pose")
        if noise is None:
            self.noise = None
        else:
            nz = _as_rows(noise, B, 2, "noise")
            self.noise = nz if np.any(nz != 0.0) else None
        self.seeds = np.broadcast_to(np.asarray(seeds, dtype=np.int64), (B,)).copy()
        r = robot.wheel_radius
        self.wheel_radii = _as_rows((r, r, r, r) if wheel_radii is None else wheel_radii, B, 4, "wheel_radii")
        self.max_pose_jump = _as_rows(max_pose_jump, B, 0, "max_pose_jump")
        self.exact = integrator == "exact"
        self.exact_exp = bool(exact_exp)

    # ------------------------------------------------------------------------------------
    def _noise_source(self, n_steps: int, block: int = 64):
        """A function k -> (B, 3) standard normals of step k (zeros for rollouts without noise).

        Each noisy rollout owns ``default_rng(seed)`` and draws 3 numbers per step in order,
        as the single loop does; drawn in blocks of steps to keep Python calls few.
        """
        noisy = np.flatnonzero((self.noise[:, 0] != 0.0) | (self.noise[:, 1] != 0.0))
        gens = [np.random.default_rng(int(self.seeds[i])) for i in noisy]
        buf = np.zeros((block, self.B, 3))
        state = {"start": -block}

        def draw(k):
            if k >= state["start"] + block:
                state["start"] = k
                m = min(block, n_steps - k)
                for j, i in enumerate(noisy):
                    buf[:m, i, :] = gens[j].standard_normal((m, 3))
            return buf[k - state["start"]]

        return noisy, draw

    def run(self, logs: bool = False) -> BatchResult:
        """Run every control step of every rollout; per-step logs only when ``logs`` is true."""
        with np.errstate(all="ignore"):
            return self._run(logs)

    def _run(self, logs: bool) -> BatchResult:
        # Layout: every per-rollout quantity is a row of length B (structure of arrays), so each
        # numpy call runs over contiguous memory; (m, B) blocks hold m such rows.
        traj, robot, B, h = self.trajectory, self.robot, self.B, self.hidden
        dt = traj.dt
        n = traj.steps
        X, Y, PHI, V, OM = (traj.x.tolist(), traj.y.tolist(), traj.phi.tolist(), traj.v.tolist(),
                            traj.omega.tolist())
        x = self.initial_pose[:, 0].copy()
        y = self.initial_pose[:, 1].copy()
        phi = self.initial_pose[:, 2].copy()
        status = np.zeros(B, dtype=np.int64)
        fail_step = np.full(B, -1, dtype=np.int64)
        alive = np.ones(B, dtype=bool)
        any_dead = False
        messages: list = [None] * B
        ctl = self.controller
        is_nn = ctl == "nn"
        expf = _exp_libm if self.exact_exp else np.exp
        uses_law = ctl in ("nn", "reference")
        sched = self.schedule
        A3 = np.ascontiguousarray(self.a.T)  # (3, B) base gains
        B3 = np.ascontiguousarray(self.b.T)  # (3, B) error slopes
        c_v, c_w = self.c_v, self.c_w
        ER = np.empty((3, B))  # robot-frame errors of the measured pose (e_xR, e_yR, e_phi)
        if is_nn:
            P = np.ascontiguousarray(self.params.T)  # (n_par, B)
            W1 = P[: 3 * h].reshape(h, 3, B)
            c1 = P[3 * h: 4 * h]
            W2 = P[4 * h: 7 * h].reshape(3, h, B)
            d2 = P[7 * h:]
            al = self.learning_rate
            bound = self.weight_bound
            bmin = float(bound.min())
            obound = self.output_bound
            omin = float(obound.min())
            keep_before = self.fallback or logs
            pbound = float(np.abs(P).max())  # an upper bound of every |weight| (see the guard)
            before = np.empty_like(P) if keep_before else None
            rr3 = np.empty((3, B))
            du_max = np.zeros((3, B))
            dw_max = np.zeros(B)
            cost_max = np.zeros(B)
            cost = np.zeros(B)
            guard_count = np.zeros(B)
            guard = np.zeros(B)
        inv_r = 1.0 / robot.wheel_radius
        lever = robot.lever
        mws = robot.max_wheel_speed
        R = self.wheel_radii
        R4 = robot.wheel_radius if bool(np.all(R == robot.wheel_radius)) else np.ascontiguousarray(R.T)
        exact = self.exact
        noise = self.noise
        if noise is not None:
            noisy_idx, draw = self._noise_source(n)
            sxy, snp = noise[:, 0].copy(), noise[:, 1].copy()
            noisy_mask = np.zeros(B, dtype=bool)
            noisy_mask[noisy_idx] = True
            all_noisy = bool(noisy_mask.all())
        E = np.empty((3, B))  # true world-frame errors ex, ey, ephi of this step
        ex, ey, eph = E[0], E[1], E[2]
        ME = E if noise is None else np.empty((3, B))  # world-frame errors of the measured pose
        e_max = np.zeros((3, B))
        e_sq = np.zeros((3, B))
        e_sum = np.zeros((3, B))
        e_abs = np.zeros((3, B))
        tmp3 = np.empty((3, B))
        pos_qmax = np.zeros(B)
        pos_sq = np.zeros(B)
        effort = np.zeros(B)
        wmax = np.zeros(B)
        Wh = np.empty((4, B))  # commanded wheel speeds FL, FR, RL, RR
        log_rows = [] if logs else None
        w_prev = np.zeros((4, B))
        jump2 = self.max_pose_jump ** 2  # (as the single loop: float(max_pose_jump) ** 2)
        gx = gy = None

        for k in range(n):
            t = k * dt
            xd, yd, phd, vd, omd = X[k], Y[k], PHI[k], V[k], OM[k]
            # 1. errors of the true pose (the log row and the metrics)
            np.subtract(xd, x, out=ex)
            np.subtract(yd, y, out=ey)
            eph[:] = wrap_angle_like_scalar(phd - phi)
            cph, sph = np.cos(phi), np.sin(phi)
            # 2. measurement (Simulation._measure)
            if noise is None:
                mx_, my_, mph = x, y, phi
                mex, mey, meph, mc, ms = ex, ey, eph, cph, sph
            else:
                z = draw(k)
                mx_ = x + sxy * z[:, 0]
                my_ = y + sxy * z[:, 1]
                mph = wrap_angle_like_scalar(phi + snp * z[:, 2])
                if not all_noisy:  # rollouts without noise see the true pose, not re-wrapped
                    mx_ = np.where(noisy_mask, mx_, x)
                    my_ = np.where(noisy_mask, my_, y)
                    mph = np.where(noisy_mask, mph, phi)
                np.subtract(xd, mx_, out=ME[0])
                np.subtract(yd, my_, out=ME[1])
                ME[2] = wrap_angle_like_scalar(phd - mph)
                mex, mey, meph = ME[0], ME[1], ME[2]
                mc, ms = np.cos(mph), np.sin(mph)
            # Simulation._measure: a non-finite measurement, or one that jumped farther than
            # max_pose_jump from the previous (good) one, stops the rollout (on_bad_pose = "stop")
            fin = None
            if not math.isfinite(mx_.sum() + my_.sum() + mph.sum()):
                fin = np.isfinite(mx_) & np.isfinite(my_) & np.isfinite(mph)
            if k > 0:
                ddx = mx_ - gx
                ddy = my_ - gy
                jumped = ddx * ddx + ddy * ddy > jump2
                if jumped.any():
                    fin = ~jumped if fin is None else fin & ~jumped
            if fin is not None and not fin[alive].all():
                bad = ~fin & alive
                for i in np.flatnonzero(bad):
                    if np.isfinite(mx_[i]) and np.isfinite(my_[i]) and np.isfinite(mph[i]):
                        problem = (f"jumped {math.hypot(ddx[i], ddy[i]):.3g} m from the previous measurement "
                                   f"(simulation.max_pose_jump = {math.sqrt(jump2[i]):g} m)")
                    else:
                        problem = "is not finite"
                    messages[i] = (f"step {k}: measured pose ({mx_[i]:.6g}, {my_[i]:.6g}, {mph[i]:.6g}) {problem}; "
                                   "no command sent (set simulation.on_bad_pose = \"hold\" to stop the wheels and "
                                   "go on)")
                status[bad] = 2
                fail_step[bad] = k
                alive &= ~bad
                any_dead = True
            gx, gy = mx_, my_
            # 3. controller: the reference law (ReferenceController.law), then the network. The
            # three error components sit in one (3, B) block so one call covers all three.
            if uses_law:
                np.multiply(mc, mex, out=ER[0])
                ER[0] += ms * mey
                np.multiply(-ms, mex, out=ER[1])
                ER[1] += mc * mey
                ER[2] = meph
                if sched == "constant":
                    KE = A3 * ER
                elif sched == "error":
                    KE = (A3 + B3 * np.abs(ER)) * ER
                else:
                    KE = (A3 + (c_v * abs(vd) + c_w * abs(omd))) * ER
                vx_r = vd * np.cos(meph) + KE[0]
                vy_r = vd * np.sin(meph) + KE[1]
                om_r = omd + KE[2]
            if is_nn:
                np.subtract(vd, vx_r, out=rr3[0])
                np.negative(vy_r, out=rr3[1])
                np.subtract(omd, om_r, out=rr3[2])
                if self.world_input:
                    XI = ME
                else:
                    XI = ER
                if keep_before:
                    before[...] = P
                # FastNetwork.train_step: forward, cost, back-propagation, update, in its order (the
                # reductions over an outer axis add the rows one after another, left to right)
                act = _sigmoid(np.add.reduce(W1 * XI[None, :, :], axis=1) + c1, expf)  # (h, B)
                u = _out(W2, act, d2, h)  # (3, B)
                s = u - rr3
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
                if self.learn_first:
                    act2 = _sigmoid(np.add.reduce(W1 * XI[None, :, :], axis=1) + c1, expf)
                    u = _out(W2, act2, d2, h)
                # divergence guard (NeuralController._ok)
                if logs or self.fallback:
                    guard = np.zeros(B)
                # Fast path: every rollout within the smallest bounds (NaN fails every test). For the
                # weights an upper bound of max |p| is carried from step to step: each update moves a
                # weight by at most max(|kk| max(1, |input|), |gg|) (|act| < 1), plus rounding; only
                # when that bound reaches the smallest weight_bound is P itself scanned
                # (docs/decisions.md#batch-guard).
                step_max = max(np.abs(kk).max() * max(1.0, np.abs(XI).max()), np.abs(gg).max())
                pbound = (pbound + step_max) * (1.0 + 1e-12)
                if not pbound <= bmin:
                    pbound = max(P.max(), -P.min())
                guarded = False
                if np.abs(u).max() <= omin and pbound <= bmin:
                    ok = None
                else:
                    guarded = True
                    umax = np.max(np.abs(u), axis=0)
                    ok = (umax <= obound) & (np.max(P, axis=0) <= bound) & (np.min(P, axis=0) >= -bound)
                if ok is not None and not ok.all():
                    badm = ~ok
                    if self.fallback:
                        P[:, badm] = before[:, badm]
                        guard[badm] = 1.0
                        u = np.where(badm, rr3, u)
                    else:
                        newly = badm & alive
                        for i in np.flatnonzero(newly):
                            if not umax[i] <= obound[i]:
                                what = (f"its output u_n is non-finite or beyond network.output_bound = "
                                        f"{obound[i]:g}")
                            else:
                                what = f"a weight is non-finite or beyond network.weight_bound = {bound[i]:g}"
                            messages[i] = (f"network diverged at step {k} (t = {t:.2f} s): {what}; lower "
                                           "network.learning_rate or the controller gains, or set "
                                           "network.guard = \"fallback\"")
                        status[newly] = 1
                        fail_step[newly] = k
                        alive &= ~newly
                        any_dead = True
                        P[:, badm] = 0.0  # a failed rollout's network is parked at zero; its values are unused
                        u = np.where(badm, 0.0, u)
                vx = vd - u[0]
                vy = -u[1]
                om = omd - u[2]
            elif ctl == "reference":
                vx, vy, om = vx_r, vy_r, om_r
            else:
                vx = np.full(B, vd)
                vy = np.zeros(B)
                om = np.full(B, omd)
            # 4. inverse kinematics with saturation (Robot.wheel_speeds_scalar)
            lo = lever * om
            vmv = vx - vy
            vpv = vx + vy
            np.multiply(vmv - lo, inv_r, out=Wh[0])
            np.multiply(vpv + lo, inv_r, out=Wh[1])
            np.multiply(vpv - lo, inv_r, out=Wh[2])
            np.multiply(vmv + lo, inv_r, out=Wh[3])
            aw = np.abs(Wh)
            wpk = np.max(aw, axis=0)
            if mws is not None:
                over = wpk > mws
                if over.any():
                    Wh *= np.where(over, mws / np.where(over, wpk, 1.0), 1.0)
                    np.abs(Wh, out=aw)
                    wpk = np.max(aw, axis=0)
            # 5. summary metrics of step k (tracking_metrics' definitions, accumulated)
            np.abs(E, out=tmp3)
            np.maximum(e_max, tmp3, out=e_max)
            e_abs += tmp3
            e_sum += E
            np.multiply(E, E, out=tmp3)
            e_sq += tmp3
            pq = tmp3[0] + tmp3[1]  # |e_xy|^2; max of the norm = sqrt of the max (sqrt is monotone)
            np.maximum(pos_qmax, pq, out=pos_qmax)
            pos_sq += pq
            effort += aw[0] + aw[1] + aw[2] + aw[3]
            np.maximum(wmax, wpk, out=wmax)
            if is_nn:
                # u_r - u_n = -(u_n - u_r) = -s exactly, unless the guard or learn-then-act changed u_n
                adu = np.abs(rr3 - u) if (guarded or self.learn_first) else np.abs(s)
                np.maximum(du_max, adu, out=du_max)
                # max_i |(J du)_i| = (|du_x| + |du_y| + l |du_w|) / r for this J (rows +-1, +-1, +-l)/r
                np.maximum(dw_max, (adu[0] + adu[1] + lever * adu[2]) * inv_r, out=dw_max)
                np.maximum(cost_max, cost, out=cost_max)
                if self.fallback:
                    guard_count += guard
            if logs:
                cols = [np.full(B, t), x, y, phi, np.full(B, xd), np.full(B, yd), np.full(B, phd), np.full(B, vd),
                        np.full(B, omd), ex, ey, eph, cph * ex + sph * ey, -sph * ex + cph * ey, eph, vx, vy, om,
                        *Wh, np.zeros(B), mx_, my_, mph]  # pose_fault: 0 (a bad pose stops the rollout)
                if is_nn:
                    cols += [*rr3, *u, cost, guard, *before]
                elif ctl == "reference":
                    cols += [vd - vx_r, -vy_r, omd - om_r]
                cols += [*w_prev]
                log_rows.append((np.column_stack(cols), alive.copy()))
                w_prev = Wh.copy()
            # 6. plant: true radii -> body twist (KinematicPlant._twist) -> SE(2) step
            S = Wh * R4  # rim speeds
            s0, s1, s2, s3 = S
            ns0 = -s0
            tvx = 0.25 * np.add.reduce(S, axis=0)
            tvy = 0.25 * (ns0 + s1 + s2 - s3)
            tom = 0.25 * (ns0 + s1 - s2 + s3) / lever
            if exact:  # integrate_twist_scalar
                th = tom * dt
                small = np.abs(th) < 1e-6
                if small.any():
                    ths = np.where(small, 1.0, th)
                    th2 = th * th
                    ca = np.where(small, 1.0 - th2 / 6.0, np.sin(ths) / ths)
                    cb = np.where(small, th / 2.0 - th2 * th / 24.0, (1.0 - np.cos(ths)) / ths)
                else:
                    ca = np.sin(th) / th
                    cb = (1.0 - np.cos(th)) / th
                dxr = (ca * tvx - cb * tvy) * dt
                dyr = (cb * tvx + ca * tvy) * dt
            else:
                dxr = tvx * dt
                dyr = tvy * dt
            nx = x + cph * dxr - sph * dyr
            ny = y + sph * dxr + cph * dyr
            nph = wrap_angle_like_scalar(phi + tom * dt)
            if any_dead:  # a failed rollout's pose stays where it failed
                x = np.where(alive, nx, x)
                y = np.where(alive, ny, y)
                phi = np.where(alive, nph, phi)
            else:
                x, y, phi = nx, ny, nph

        steps = np.where(alive, n, fail_step)
        acc = (e_max, e_sq, e_sum, e_abs, np.sqrt(pos_qmax), pos_sq, effort, wmax)
        nn = (du_max, dw_max, cost, cost_max, guard_count) if is_nn else None
        metrics = self._finish(dt, steps, acc, nn, alive)
        final = np.column_stack([x, y, phi])
        results = self._results(log_rows, alive, fail_step, final) if logs else None
        return BatchResult(metrics, status, fail_step, messages, final, results)

    def _finish(self, dt, steps, acc, nn, alive):
        """The metric arrays from the accumulations (:func:`mecanum.metrics.metrics_from_sums`: one definition
        for both loops). The wheel-speed deviation ``dw_max`` was accumulated with this robot's J."""
        e_max, e_sq, e_sum, e_abs, pos_max, pos_sq, effort, wmax = acc
        sums = dict(e_max=e_max, e_sq=e_sq, e_sum=e_sum, e_abs=e_abs, pos_max=pos_max, pos_sq=pos_sq, effort=effort,
                    wheel_max=wmax, pose_faults=np.zeros(len(steps)))  # a bad pose stops the rollout: no fault held
        if nn is not None:
            du_max, dw_max, cost_last, cost_max, guard_count = nn
            sums.update(du_max=du_max, dw_max=dw_max, cost_last=cost_last, cost_max=cost_max, guard_events=guard_count)
        m = {k: np.array(v, dtype=float) for k, v in metrics_from_sums(steps, dt, **sums).items()}  # own copies
        failed = ~alive
        if failed.any():  # a failed rollout has no metrics (docs/decisions.md#failed-rollouts)
            for key, v in m.items():
                if key != "steps":
                    v[failed] = np.nan
        return m

    def _results(self, log_rows, alive, fail_step, final):
        cols = list(BASE_COLUMNS)
        if self.controller == "nn":
            cols += ["ur1", "ur2", "ur3", "un1", "un2", "un3", "cost", "guard", *param_names(self.hidden)]
        elif self.controller == "reference":
            cols += ["ur1", "ur2", "ur3"]
        cols += list(_PLANT_COLUMNS)
        out = []
        if log_rows:
            data = np.stack([r for r, _ in log_rows], axis=0)  # (N, B, ncols)
            live = np.stack([a for _, a in log_rows], axis=0)  # (N, B)
        for i in range(self.B):
            rows = data[live[:, i], i, :] if log_rows else np.zeros((0, len(cols)))
            info = {"controller": self.controller, "status": STATUS[0] if alive[i] else "failed",
                    "fail_step": int(fail_step[i]),
                    "guard_events": ([int(k) for k in np.flatnonzero(rows[:, cols.index("guard")])]
                                     if self.controller == "nn" else [])}
            out.append(Result(cols, np.ascontiguousarray(rows), tuple(final[i].tolist()), self.trajectory.dt, info,
                              robot=self.robot))
        return out


def _exp_libm(x: np.ndarray) -> np.ndarray:
    """exp by Python's ``math.exp`` element by element: bit-identical to the single loop, slow."""
    return np.fromiter(map(math.exp, x.ravel().tolist()), dtype=float, count=x.size).reshape(x.shape)


def _sigmoid(z: np.ndarray, exp=np.exp) -> np.ndarray:
    """The network's sigmoid by the operations of the scalar ``_sig`` (one branch per sign)."""
    e = exp(-np.abs(z))
    # numerator 1 where z >= 0, else e (e <= 1 for z >= 0 and e > 0 for z < 0): a branch-free select
    return np.maximum(e, z >= 0.0) / (1.0 + e)


def _out(W2, act, d2, h):
    """u_n = W2 a + b2 as a (3, B) block, summed over hidden units left to right like FastNetwork."""
    u = W2[:, 0] * act[0]
    for i in range(1, h):
        u += W2[:, i] * act[i]
    u += d2
    return u


# ----------------------------------------------------------------------------------------
# From configurations: the shared part, the per-rollout arrays, and the single-loop oracle.
# ----------------------------------------------------------------------------------------
#: Config fields the batch may vary per rollout; every other field must be the same in a batch.
PER_ROLLOUT_FIELDS = frozenset({
    "controller.a", "controller.b", "controller.c_v", "controller.c_w",
    "network.learning_rate", "network.init", "network.init_scale", "network.seed", "network.weight_bound",
    "network.output_bound",
    "simulation.initial_pose", "simulation.seed", "simulation.max_pose_jump",
    "scenario.offset", "scenario.noise_xy", "scenario.noise_phi", "scenario.radius_mismatch",
})


def structure_key(cfg) -> tuple:
    """What rollouts must share to run in one batch: every field outside :data:`PER_ROLLOUT_FIELDS`."""
    from .config import iter_fields

    key = []
    for sec, name, _default, _spec in iter_fields():
        if f"{sec}.{name}" in PER_ROLLOUT_FIELDS:
            continue
        v = getattr(getattr(cfg, sec), name)
        key.append((sec, name, tuple(map(tuple, v)) if isinstance(v, list) and v and isinstance(v[0], list)
                    else tuple(v) if isinstance(v, list) else v))
    return tuple(key)


def batchable(cfg) -> str | None:
    """None when ``cfg`` can run in the batch simulator, else the reason it cannot."""
    if cfg.simulation.plant != "kinematic":
        return f"simulation.plant = {cfg.simulation.plant!r} (only the kinematic plant is vectorised)"
    if cfg.controller.type not in ("nn", "reference", "feedforward"):
        return f"controller.type = {cfg.controller.type!r} (the batch runs nn, reference and feedforward)"
    if cfg.scenario.name not in BATCH_SCENARIOS:
        return f"scenario.name = {cfg.scenario.name!r} (the batch models {', '.join(BATCH_SCENARIOS)})"
    if cfg.simulation.on_bad_pose != "stop":
        return "simulation.on_bad_pose = 'hold' (the batch stops a rollout at a bad pose)"
    return None


def _initial_params(cfg):
    from .controllers.network import initial_params
    from .controllers.neural import read_weights_csv

    n = cfg.network
    if n.weights_file:
        return read_weights_csv(n.weights_file, n.hidden)
    if n.init == "zeros":  # no generator needed (making one costs more than the zeros)
        return [0.0] * (7 * n.hidden + 3)
    return initial_params(n.hidden, n.init, n.init_scale, np.random.default_rng(n.seed))


#: Scenarios (``scenario.name``) the batch models; the others (actuator lag, pushes) run in the single loop.
BATCH_SCENARIOS = ("nominal", "offset", "noise", "wheel_mismatch")


def rollout_world(cfg, traj, pert: Perturbation):
    """(start pose or None, noise or None, true wheel radii or None) of one rollout.

    The configured scenario (:func:`mecanum.scenarios.setup`: its start pose, noise, true
    radii) first, then the perturbation: its offset is added to that start (or to the path's
    first sample), its noise replaces the scenario's, its radius errors scale the true radii.
    Both loops take a rollout's world from here, so they agree by construction.
    """
    from .experiment import build_robot
    from .scenarios import setup

    sc = setup(cfg.scenario.name, cfg.scenario, traj, build_robot(cfg))
    start = sc.initial_pose if sc.initial_pose is not None else cfg.simulation.initial_pose
    if pert.offset != (0.0, 0.0, 0.0):
        if start is None:
            start = (float(traj.x[0]), float(traj.y[0]), float(traj.phi[0]))
        start = tuple(float(b) + float(o) for b, o in zip(start, pert.offset))
    noise = tuple(pert.noise) if pert.noisy else sc.noise
    radii = sc.plant_options.get("wheel_radii")
    if pert.radius_error != (0.0, 0.0, 0.0, 0.0):
        base = radii if radii is not None else (cfg.robot.wheel_radius,) * 4
        radii = tuple(b * (1.0 + e) for b, e in zip(base, pert.radius_error))
    return start, noise, radii


def rollout_arrays(configs, perturbations, trajectory, check: bool = True) -> dict:
    """Keyword arrays for :class:`BatchSimulation` from per-rollout configs and perturbations.

    All configs must share :func:`structure_key` (checked unless ``check`` is false, for callers
    that built them so); the first one gives the shared part.
    """

    cfgs = list(configs)
    perts = list(perturbations) if perturbations is not None else [Perturbation()] * len(cfgs)
    if len(perts) != len(cfgs):
        raise ValueError("rollout_arrays: one perturbation per config")
    c0 = cfgs[0]
    why = batchable(c0)
    if why:
        raise ConfigError(f"batch: cannot vectorise {why}")
    k0 = structure_key(c0)
    for i, c in enumerate(cfgs[1:] if check else [], 1):
        if structure_key(c) != k0:
            diff = next(f"{s}.{n}" for (s, n, v), (_, _, w) in zip(k0, structure_key(c)) if v != w)
            raise ConfigError(f"batch: rollout {i} differs from rollout 0 in {diff}, which a batch must share")
    r = c0.robot.wheel_radius
    t0 = (float(trajectory.x[0]), float(trajectory.y[0]), float(trajectory.phi[0]))
    starts, noises, radii = [], [], []
    for c, p in zip(cfgs, perts):
        st, nz, rd = rollout_world(c, trajectory, p)
        starts.append(st if st is not None else t0)
        noises.append(nz if nz is not None else (0.0, 0.0))
        radii.append(rd if rd is not None else (r, r, r, r))
    kw = dict(
        controller=c0.controller.type, schedule=c0.controller.schedule,
        a=[c.controller.a for c in cfgs], b=[c.controller.b for c in cfgs],
        c_v=[c.controller.c_v for c in cfgs], c_w=[c.controller.c_w for c in cfgs],
        hidden=c0.network.hidden, input_frame=c0.network.input_frame, order=c0.network.order,
        guard=c0.network.guard, weight_bound=[c.network.weight_bound for c in cfgs],
        output_bound=[c.network.output_bound for c in cfgs],
        learning_rate=[c.network.learning_rate for c in cfgs],
        initial_pose=starts, noise=noises, seeds=[c.simulation.seed for c in cfgs], wheel_radii=radii,
        max_pose_jump=[c.simulation.max_pose_jump for c in cfgs], integrator=c0.simulation.integrator,
    )
    if c0.controller.type == "nn":
        kw["params"] = [_initial_params(c) for c in cfgs]
    return kw


def batch_from_configs(configs, perturbations=None, trajectory=None, exact_exp: bool = False) -> BatchSimulation:
    """A :class:`BatchSimulation` of one rollout per config (all sharing :func:`structure_key`)."""
    from .experiment import build_robot, build_trajectory

    cfgs = list(configs)
    traj = trajectory if trajectory is not None else build_trajectory(cfgs[0])
    kw = rollout_arrays(cfgs, perturbations, traj)
    return BatchSimulation(traj, build_robot(cfgs[0]), len(cfgs), exact_exp=exact_exp, **kw)


def single_rollout(cfg, perturbation: Perturbation | None = None, trajectory=None):
    """The same rollout by the single-robot loop (:class:`~mecanum.simulate.Simulation`): the oracle.

    Without a perturbation this is exactly :func:`mecanum.experiment.run_config` (through
    :func:`mecanum.scenarios.build_simulation`). Returns the :class:`~mecanum.simulate.Result`;
    raises as the single loop does (DivergenceError, PoseError, PlantError). Works for any
    plant, controller and scenario (no vectorisation).
    """
    import dataclasses

    from .experiment import build_controller, build_robot, build_trajectory
    from .scenarios import build_simulation, setup
    from .simulate import Simulation

    p = perturbation or Perturbation()
    traj = trajectory if trajectory is not None else build_trajectory(cfg)
    ctl = build_controller(cfg)
    if p == Perturbation():
        return build_simulation(cfg, traj, ctl).run(cfg.simulation.seed)
    if cfg.simulation.plant != "kinematic":
        raise ConfigError("perturb.*: only the kinematic plant takes sweep perturbations; use scenario.* fields")
    from .plants.kinematic import KinematicPlant

    model = build_robot(cfg)
    sc = setup(cfg.scenario.name, cfg.scenario, traj, model)
    if sc.max_wheel_speed is not None:
        model = dataclasses.replace(model, max_wheel_speed=sc.max_wheel_speed)
    start, noise, radii = rollout_world(cfg, traj, p)
    options = dict(sc.plant_options)
    if radii is not None:
        options["wheel_radii"] = radii
    plant = KinematicPlant(dataclasses.replace(model, max_wheel_speed=None), integrator=cfg.simulation.integrator,
                           **options)
    sim = Simulation(traj, ctl, plant, model, start, noise, on_bad_pose=cfg.simulation.on_bad_pose,
                     max_pose_jump=cfg.simulation.max_pose_jump)
    return sim.run(cfg.simulation.seed)
