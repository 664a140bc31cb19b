"""The paper's neural controller: a 3-h-3 network imitating the reference law online.

Every control step (NOTES items 8-10): the input is the tracking error (robot frame by
default), the supervisor (the reference law) gives the correction u_r, the network's
output u_n is the correction actually applied, q_n = [vx_d, vy_d, Omega_d] - u_n (eq. 8, the
desired body twist of the reference sample; [V_d, 0, Omega_d] on a tangent heading), and
one back-propagation step (eq. 9) pulls u_n toward u_r. In ``act-then-learn`` order (the
default) the command uses u_n from before this step's update.

A divergence guard checks every output and every updated parameter: a non-finite value or
one beyond ``weight_bound`` never reaches the wheels. With ``guard = "stop"`` the run ends
with a :class:`~mecanum.controllers.base.DivergenceError` naming the step; with
``"fallback"`` the step is driven by the reference law, the bad update is discarded, and
the event is logged (column ``guard``).
"""

from __future__ import annotations

from dataclasses import dataclass

import math
from math import cos, fmod, hypot, pi, sin
from pathlib import Path

import numpy as np

from mecanum.fields import check_field, spec
from mecanum.errors import ConfigError
from mecanum.errors import DivergenceError
from mecanum.model.network import FastNetwork, ParamLayout, initial_params, param_names
from mecanum.controllers import nn_fused
from mecanum.controllers.reference import ReferenceController, make_schedule, tracking_errors

_TWO_PI = 2.0 * pi  # (as mecanum.model.geometry's wrap_angle_scalar)

__all__ = ["NeuralController", "read_weights_csv", "weights_from_config", "from_config", "divergence_message"]


@dataclass(frozen=True)
class NetworkConfig:
    """``[network]``: the paper's 3-h-3 network and its online training (eqs. 7, 9)."""

    hidden: int = spec(3, "int", "-", "Hidden neurons h of the 3-h-3 network (the paper: 3).", lo=1, hi=64)
    learning_rate: float = spec(1.0, "float", "-", "Back-propagation learning rate alpha; 0 freezes the network.",
                                lo=0, hi=10)
    init: str = spec("zeros", "str", "-", "Initial weights: `zeros` (the paper) or `random` (seeded, small).",
                     choices=("zeros", "random"))
    init_scale: float = spec(0.1, "float", "-", "Standard deviation of the `random` initial weights.", lo=0,
                             hi=10, lo_open=True)
    seed: int = spec(0, "int", "-", "Seed of the `random` initial weights.", lo=0, hi=2**63 - 1)
    input_frame: str = spec("robot", "str", "-", "Network input: the `robot`-frame error e_R or the `world`-frame e.",
                            choices=("robot", "world"))
    order: str = spec("act-then-learn", "str", "-",
                      "`act-then-learn`: command from the output before this step's update (default); "
                      "`learn-then-act`: update first.", choices=("act-then-learn", "learn-then-act"))
    guard: str = spec("stop", "str", "-",
                      "On a non-finite or out-of-bound weight or output: `stop` the run with an error, or "
                      "`fallback` to the reference controller and log it.", choices=("stop", "fallback"))
    weight_bound: float = spec(1e3, "float", "-", "Divergence guard: largest allowed |weight| or |bias|.",
                               lo=0, hi=1e12, lo_open=True)
    output_bound: float = spec(10.0, "float", "m/s, m/s, rad/s",
                               "Divergence guard: largest allowed |u_n| component (a correction beyond it is "
                               "no command for a robot).", lo=0, hi=1e6, lo_open=True)
    weights_file: str | None = spec(None, "str", "-",
                                    "Start from the last row of this weights.csv (from `mecanum train` or a run).",
                                    optional=True)


def weights_from_config(n: NetworkConfig, path=None) -> list[float]:
    """The checked initial weights of the ``[network]`` section ``n``: from ``path`` (a weights.csv;
    default ``n.weights_file``), else ``network.init``. Every command that reads weights (run,
    sweep, the batch, export-c, verify-c) goes through here: one validation for all."""
    path = path if path is not None else n.weights_file
    if path:
        return read_weights_csv(path, n.hidden, n.weight_bound)
    return initial_params(n.hidden, n.init, n.init_scale, np.random.default_rng(n.seed))


def read_weights_csv(path, hidden: int = 3, weight_bound: float | None = None) -> list[float]:
    """The last row's parameters of a ``weights.csv`` (columns step, W1_.., b1_.., W2_.., b2_..).

    Refused (ConfigError): a file that is not a bounded regular CSV, missing or duplicate
    columns, non-numbers, non-finite weights and, given ``weight_bound``, one beyond it."""
    from mecanum.io.files import read_csv_table

    p = Path(path)
    names = param_names(hidden)
    header, rows = read_csv_table(p, "network.weights_file")
    missing = [n for n in names if n not in header]
    if missing:
        raise ConfigError(f"network.weights_file: {p} lacks columns {', '.join(missing[:4])} "
                          f"(is it for hidden = {hidden}?)")
    last = rows[-1]
    if len(last) != len(header):
        raise ConfigError(f"network.weights_file: {p} last row has {len(last)} values for {len(header)} columns")
    try:
        vals = [float(last[header.index(n)]) for n in names]
    except (ValueError, IndexError):
        raise ConfigError(f"network.weights_file: {p} last row is not all numbers") from None
    if not all(math.isfinite(v) for v in vals):
        raise ConfigError(f"network.weights_file: {p} last row holds a non-finite weight")
    big = max(range(len(vals)), key=lambda i: abs(vals[i]))
    if weight_bound is not None and abs(vals[big]) > weight_bound:
        raise ConfigError(f"network.weights_file: {p}: {names[big]} = {vals[big]:.6g} is beyond "
                          f"network.weight_bound = {weight_bound:g}")
    return vals


def divergence_message(k: int, t: float, output_bad: bool, output_bound: float, weight_bound: float) -> str:
    """The message of the DivergenceError of step k at t (s) (both loops): ``output_bad`` when the
    output u_n failed the guard, else a weight did."""
    if output_bad:
        what = f"its output u_n is non-finite or beyond network.output_bound = {output_bound:g}"
    else:
        what = f"a weight is non-finite or beyond network.weight_bound = {weight_bound:g}"
    return (f"network diverged at step {k} (t = {t:.2f} s): {what}; lower network.learning_rate or the "
            "controller gains, or set network.guard = \"fallback\"")


class NeuralController:
    """The online-trained network driving the robot, supervised by a reference controller.

    Parameters
    ----------
    hidden : int
        Hidden neurons h (the paper: 3).
    learning_rate : float
        alpha of eq. 9; 0 freezes the network.
    params : sequence of float or None
        Initial flat parameters (``weights.csv`` order); None = zeros.
    supervisor : ReferenceController or None
        The reference law giving u_r (default: the error-scheduled law).
    input_frame : {"robot", "world"}
        Network input: robot-frame error e_R (default) or world-frame error e.
    order : {"act-then-learn", "learn-then-act"}
        Whether the command uses the output before (default) or after this step's update.
    guard : {"stop", "fallback"}
        What the divergence guard does (module docstring).
    weight_bound : float
        Largest allowed |parameter|.
    output_bound : float
        Largest allowed |u_n| component (m/s, m/s, rad/s).
    """

    name = "nn"

    def __init__(self, hidden=3, learning_rate=1.0, params=None, supervisor=None, input_frame="robot",
                 order="act-then-learn", guard="stop", weight_bound=1e3, output_bound=10.0):

        hidden = check_field(NetworkConfig, "network.hidden", hidden)
        learning_rate = check_field(NetworkConfig, "network.learning_rate", learning_rate)
        check_field(NetworkConfig, "network.input_frame", input_frame)
        check_field(NetworkConfig, "network.order", order)
        check_field(NetworkConfig, "network.guard", guard)
        weight_bound = check_field(NetworkConfig, "network.weight_bound", weight_bound)
        output_bound = check_field(NetworkConfig, "network.output_bound", output_bound)
        n_par = ParamLayout(hidden).size
        if params is not None:
            params = [float(v) for v in params]
            if len(params) != n_par or not all(math.isfinite(v) for v in params):
                raise ConfigError(f"network: initial parameters must be {n_par} finite numbers "
                                  f"for hidden = {hidden}")
            if max(abs(v) for v in params) > weight_bound:
                raise ConfigError(f"network: an initial weight is {max(abs(v) for v in params):.3g}, beyond "
                                  f"network.weight_bound = {weight_bound:g}")
        self.hidden = hidden
        self.initial = list(params) if params is not None else [0.0] * n_par
        self.net = FastNetwork(hidden, self.initial, learning_rate)
        self.supervisor = supervisor if supervisor is not None else ReferenceController()
        self.world_input = input_frame == "world"
        self.learn_first = order == "learn-then-act"
        self.fallback = guard == "fallback"
        self.bound = float(weight_bound)
        self.out_bound = float(output_bound)
        self.log_columns = ("ur1", "ur2", "ur3", "un1", "un2", "un3", "cost", "guard", *param_names(hidden))
        self.guard_events: list[int] = []
        self._last: tuple | None = ()
        self._raw: tuple = ()  # a fused step's numbers for its log row (log_values)
        self._fp = self._plan = self._fq = None  # the parameter list classified, its plan, its state: fused()

    def reset(self, trajectory=None, robot=None) -> None:
        """Restore the initial parameters and clear the guard's event list."""
        self.net.params = list(self.initial)
        self.guard_events = []
        self.supervisor.reset(trajectory, robot)
        self._fp = None

    def fused(self, p):
        """How :meth:`command` steps from the parameter list ``p``: (kernel, supervisor, schedule, gains,
        bounds, symmetric, learn-then-act order) with the :mod:`~mecanum.controllers.nn_fused` kernel that is exact for these settings (the
        symmetric one when ``p`` is symmetric; its state in ``_fq``), or None for the general code. Kept
        (``_fp``, ``_plan``) until ``net.params`` is another list."""
        self._fp, self._plan = p, None
        lf = bool(self.learn_first)
        if nn_fused.eligible(self, lf):
            sup = self.supervisor
            q = nn_fused.symmetric(p)
            self._fq = p if q is None else q
            kern = (nn_fused.kernel_full_lf, nn_fused.kernel_sym_lf) if lf else (nn_fused.kernel_full,
                                                                                nn_fused.kernel_sym)
            self._plan = (kern[q is not None], sup, sup.schedule, nn_fused.gains(sup.schedule),
                          *nn_fused.bounds(self.out_bound, self.bound), q is not None, lf)
        return self._plan

    def _ok(self, u, p) -> bool:
        """The guard: every output within out_bound and every weight finite and within bound.

        One C call settles the usual case: the Euclidean norm of the weights (math.hypot, inf for
        an inf and NaN for a NaN among them) bounds each weight's magnitude, so a norm clearly
        below the bound proves them all in bounds and finite. Otherwise the exact per-weight test
        decides (docs/decisions.md#cheaper-guard).
        """
        o = self.out_bound
        if not (abs(u[0]) <= o and abs(u[1]) <= o and abs(u[2]) <= o):
            return False
        b = self.bound
        if hypot(*p) < b * 0.999999999:  # the margin covers the norm's last-bit rounding
            return True
        s = sum(p)  # NaN anywhere makes the sum NaN, and NaN != NaN
        return s == s and max(p) <= b and min(p) >= -b

    def command(self, k, t, pose, ref):
        """Body twist q_n = [vx_d, vy_d, Omega_d] - u_n (m/s, m/s, rad/s); trains the network once.

        Where a fused kernel is exact (:meth:`fused`) it does the step, the general code (:meth:`_command`)
        otherwise and whenever the kernel's sufficient guard does not pass."""
        if self.learn_first:
            return self._command_lf(k, t, pose, ref)
        net = self.net
        p = net.params
        plan = self._plan if p is self._fp else self.fused(p)
        # (a plan of the other order: learn_first changed since it was made; the general step, then a new plan)
        if plan is None or plan[7] or self.supervisor is not plan[1] or plan[1].schedule is not plan[2]:
            return self._command(k, t, pose, ref)
        x, y, phi = pose
        xd, yd, phd, vxd, vyd, omd = ref
        ex = xd - x  # tracking_errors, wrap_angle_scalar
        ey = yd - y
        eph = fmod(phd - phi + pi, _TWO_PI)
        if eph < 0.0:
            eph += _TWO_PI
        eph -= pi
        if eph <= -pi:
            eph += _TWO_PI
        c, s = cos(phi), sin(phi)
        exr, eyr = c * ex + s * ey, -s * ex + c * ey
        kern = plan[0]
        if self.world_input:
            x0, x1 = ex, ey
        else:
            x0, x1 = exr, eyr
        st, u0, u1, u2, r0, r1, r2, ok = kern(self._fq, net.learning_rate, plan[3], x0, x1, eph, exr, eyr, vxd, vyd,
                                              omd, plan[4], plan[5])
        if not ok:
            return self._command(k, t, pose, ref)
        if plan[6]:  # the symmetric kernel: its 10 values as the 24 parameters (nn_fused.expand)
            wa, wb, wc, cc, va, vb, vc, d0, d1, d2 = st
            net.params = self._fp = [wa, wb, wc, wa, wb, wc, wa, wb, wc, cc, cc, cc, va, va, va, vb, vb, vb, vc, vc,
                                     vc, d0, d1, d2]
        else:
            net.params = self._fp = st
        self._fq = st
        self._last, self._raw = None, (r0, r1, r2, u0, u1, u2, p)  # log_values() builds the row on demand
        return vxd - u0, vyd - u1, omd - u2

    def _command_lf(self, k, t, pose, ref):
        """:meth:`command` in the learn-then-act order: its ``_lf`` kernels where exact (the lines of
        :meth:`command`, the command from the updated network's output), else the general code."""
        net = self.net
        p = net.params
        plan = self._plan if p is self._fp else self.fused(p)
        if plan is None or not plan[7] or self.supervisor is not plan[1] or plan[1].schedule is not plan[2]:
            return self._command(k, t, pose, ref)
        x, y, phi = pose
        xd, yd, phd, vxd, vyd, omd = ref
        ex = xd - x
        ey = yd - y
        eph = fmod(phd - phi + pi, _TWO_PI)
        if eph < 0.0:
            eph += _TWO_PI
        eph -= pi
        if eph <= -pi:
            eph += _TWO_PI
        c, s = cos(phi), sin(phi)
        exr, eyr = c * ex + s * ey, -s * ex + c * ey
        kern = plan[0]
        if self.world_input:
            x0, x1 = ex, ey
        else:
            x0, x1 = exr, eyr
        st, n0, n1, n2, r0, r1, r2, ok, u0, u1, u2 = kern(self._fq, net.learning_rate, plan[3], x0, x1, eph, exr,
                                                          eyr, vxd, vyd, omd, plan[4], plan[5])
        if not ok:
            return self._command(k, t, pose, ref)
        if plan[6]:
            wa, wb, wc, cc, va, vb, vc, d0, d1, d2 = st
            net.params = self._fp = [wa, wb, wc, wa, wb, wc, wa, wb, wc, cc, cc, cc, va, va, va, vb, vb, vb, vc, vc,
                                     vc, d0, d1, d2]
        else:
            net.params = self._fp = st
        self._fq = st
        self._last, self._raw = None, (r0, r1, r2, n0, n1, n2, p, u0, u1, u2)  # (log_values)
        return vxd - n0, vyd - n1, omd - n2

    def _command(self, k, t, pose, ref):
        """:meth:`command` by the general code, the exact guard deciding."""
        ex, ey, eph, exr, eyr = tracking_errors(pose, ref)
        vd, vyd, omd = ref[3], ref[4], ref[5]
        vx_r, vy_r, om_r = self.supervisor.law(t, exr, eyr, eph, ref)
        r0, r1, r2 = vd - vx_r, vyd - vy_r, omd - om_r
        net = self.net
        before = net.params
        if self.world_input:
            x0, x1 = ex, ey
        else:
            x0, x1 = exr, eyr
        un, cost = net.train_step(x0, x1, eph, r0, r1, r2)
        if self.learn_first:
            un = net.forward(x0, x1, eph)
        guard = 0
        if not self._ok(un, net.params):
            if not self.fallback:
                raise DivergenceError(divergence_message(k, t, not all(abs(v) <= self.out_bound for v in un),
                                                         self.out_bound, self.bound), step=k, t=t)
            net.params = before
            self.guard_events.append(k)
            guard = 1
            un = (r0, r1, r2)  # the reference law's own correction drives this step
        self._last = (r0, r1, r2, un[0], un[1], un[2], cost, guard, *before)
        return vd - un[0], vyd - un[1], omd - un[2]

    def log_values(self) -> tuple:
        """The last step's log row (:attr:`log_columns`); after a fused step built here, on first request."""
        row = self._last
        if row is None:  # a fused step: u_r, u_n, the cost before the update (network.step3), no guard, before
            raw = self._raw
            if len(raw) == 7:  # act-then-learn: u_n applied is the output before the update
                r0, r1, r2, u0, u1, u2, p = raw
                s0, s1, s2 = u0 - r0, u1 - r1, u2 - r2
                row = self._last = (r0, r1, r2, u0, u1, u2, 0.5 * (s0 * s0 + s1 * s1 + s2 * s2), 0, *p)
            else:  # learn-then-act: u_n applied (n), the cost from the output before the update (u)
                r0, r1, r2, n0, n1, n2, p, u0, u1, u2 = raw
                s0, s1, s2 = u0 - r0, u1 - r1, u2 - r2
                row = self._last = (r0, r1, r2, n0, n1, n2, 0.5 * (s0 * s0 + s1 * s1 + s2 * s2), 0, *p)
        return row


def from_config(cfg, params=None, learning_rate=None, guard=None) -> NeuralController:
    """The network of ``[network]`` supervised by the law of ``[controller]``.

    ``params`` (flat list), ``learning_rate`` and ``guard`` override the configuration's
    initial weights (weights_file / init), alpha and guard; every other setting comes from
    ``cfg``, so variants (the comparison table, the registry's nn_* entries) cannot drift.
    """
    n = cfg.network
    if params is None:
        params = weights_from_config(n)
    return NeuralController(n.hidden, n.learning_rate if learning_rate is None else learning_rate, params,
                            ReferenceController(make_schedule(cfg.controller)), n.input_frame, n.order,
                            guard or n.guard, n.weight_bound, n.output_bound)

