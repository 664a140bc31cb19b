"""The closed loop of :mod:`mecanum.sim.loop` over B rollouts at once, as numpy arrays ``(B, ...)``.

Every rollout shares the trajectory, the controller's robot model, the controller type
(``nn``, ``reference`` or ``feedforward``), the gain-schedule kind, the network's shape,
input frame, order and guard, and the integrator. Per rollout (arrays of length B):
initial pose, measurement noise and its seed, the true wheel radii (a mismatch the
controller does not know of), the schedule's gains, the learning rate, the initial
weights and the guard's bound.

Each rollout does exactly the arithmetic of the single-robot loop, in the same order
(:class:`~mecanum.sim.loop.Simulation` with :class:`~mecanum.plants.kinematic.KinematicPlant`
and the controllers of :mod:`mecanum.controllers`), so it agrees with it to rounding of the
transcendental functions (numpy's sin/cos/exp against Python's math; tested to 1e-12).
Elementwise arithmetic makes each rollout independent of the others: its result does not
depend on which batch or chunk it ran in (docs/decisions.md#batch-independence).

A rollout whose network diverges (guard ``stop``) or whose measured pose turns non-finite
is marked failed with the step, the way the single loop raises at that step; the others
go on. Summary metrics are accumulated step by step and finished by
:func:`mecanum.analysis.metrics.metrics_from_sums` (the definitions :func:`mecanum.analysis.metrics.tracking_metrics`
shares), so no per-step log is kept unless asked for.

This module holds the loop (:class:`BatchSimulation`), an orchestrator over the batch kernels that
live beside their scalar twins (:meth:`~mecanum.model.robot.Robot.wheel_speeds_rows`,
:func:`~mecanum.model.geometry.integrate_twist_rows`, :func:`~mecanum.controllers.reference.law_rows`,
:class:`~mecanum.model.network.BatchNetwork`, :func:`~mecanum.plants.kinematic.kinematic_step_rows`,
:class:`~mecanum.sim.loop.BatchMeasurement`), and :func:`batch_from_configs`; the rest lives beside
it and is re-exported here: :mod:`mecanum.sim.batch.parts` (per-run state, the controllers' batch
twins, metric sums, the step log), :mod:`mecanum.sim.batch.result` (:class:`BatchResult`, metric finishing, per-rollout logs) and
:mod:`mecanum.sim.batch.rollouts` (:class:`Perturbation`, what a batch shares, rollout arrays from
configs, the single-loop oracle :func:`single_rollout`).
"""

from __future__ import annotations

import numpy as np

from mecanum.controllers.reference import schedule_rows
from mecanum.model.geometry import wrap_angle_like_scalar
from mecanum.model.network import BatchNetwork, ParamLayout, exp_libm
from mecanum.plants.kinematic import kinematic_step_rows
from mecanum.sim.batch.parts import (POSE_ERROR, FeedforwardRows, NeuralRows, ReferenceRows, Rollouts, StepLog, Sums,
                                     as_rows, errors_rows)
from mecanum.sim.batch.result import STATUS, BatchResult, finish_metrics, join_results, result_logs
from mecanum.sim.loop import BatchMeasurement, step_motion
from mecanum.sim.batch.rollouts import (BATCH_SCENARIOS, PER_ROLLOUT_FIELDS, Perturbation, batchable, rollout_arrays, rollout_world, single_rollout, structure_key)  # (re-exported)
from mecanum.errors import ConfigError
from mecanum.config import ControllerConfig, NetworkConfig, SimulationConfig

__all__ = ["BatchSimulation", "BatchResult", "Perturbation", "STATUS", "wrap_angle_like_scalar",
           "batch_from_configs", "single_rollout", "rollout_arrays"]

#: The batch loop's implementations: the numpy reference and the compiled kernel (extra ``fast``).
BACKENDS = ("numpy", "numba")


def compiled_backend():
    """:mod:`mecanum.sim.batch.compiled` (imports numba), or a ConfigError saying how to get it."""
    try:
        from mecanum.sim.batch import compiled
    except ImportError as exc:
        raise ConfigError(f"backend = 'numba' needs numba: pip install 'mecanum[fast]' ({exc})") from None
    return compiled


# BatchSimulation's defaults are the config table's (never repeated literals), so a bare
# BatchSimulation(traj, robot, B) runs the same loop as the default configuration.
_CTL, _NET, _SIM = ControllerConfig(), NetworkConfig(), SimulationConfig()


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
    backend : {"numpy", "numba"}
        ``numba`` runs summary runs in one compiled call per block (:mod:`mecanum.sim.batch.compiled`,
        extra ``fast``): the single loop's arithmetic with libm's exp, so its numbers are the
        numpy loop's with ``exact_exp=True``, bit for bit; logged runs take that numpy path.
        ``numpy`` (the default) is the reference (docs/decisions.md#batch-numba).
    """

    def __init__(self, trajectory, robot, batch: int, controller: str = _CTL.type, schedule: str = _CTL.schedule,
                 a=tuple(_CTL.a), b=tuple(_CTL.b), c_v=_CTL.c_v, c_w=_CTL.c_w, hidden: int = _NET.hidden,
                 params=None, learning_rate=_NET.learning_rate, input_frame: str = _NET.input_frame,
                 order: str = _NET.order, guard: str = _NET.guard, weight_bound=_NET.weight_bound,
                 output_bound=_NET.output_bound, initial_pose=None, noise=None, seeds=_SIM.seed, wheel_radii=None,
                 max_pose_jump=_SIM.max_pose_jump, integrator: str = _SIM.integrator, exact_exp: bool = False,
                 backend: str = "numpy"):
        B = int(batch)
        if B < 1:
            raise ConfigError(f"batch: needs at least one rollout (got {batch})")
        if controller not in ("nn", "reference", "feedforward"):
            raise ConfigError(f"controller.type: the batch simulator runs nn, reference or feedforward "
                              f"(got {controller!r})")
        if schedule not in ("constant", "error", "speed"):
            raise ConfigError(f"controller.schedule: must be one of constant, error, speed (got {schedule!r})")
        if backend not in BACKENDS:
            raise ConfigError(f"backend: must be one of {', '.join(BACKENDS)} (got {backend!r})")
        if integrator not in ("exact", "euler"):
            raise ConfigError(f"simulation.integrator: must be exact or euler (got {integrator!r})")
        self.trajectory = trajectory
        self.robot = robot
        self.B = B
        self.controller = controller
        self.schedule = schedule
        self.a = as_rows(a, B, 3, "a")
        self.b = as_rows(b, B, 3, "b")
        self.c_v = as_rows(c_v, B, 0, "c_v")
        self.c_w = as_rows(c_w, B, 0, "c_w")
        self.hidden = h = int(hidden)
        n_par = ParamLayout(h).size
        self.params = np.zeros((B, n_par)) if params is None else as_rows(params, B, n_par, "params")
        self.learning_rate = as_rows(learning_rate, B, 0, "learning_rate")
        self.weight_bound = as_rows(weight_bound, B, 0, "weight_bound")
        self.output_bound = as_rows(output_bound, B, 0, "output_bound")
        self.world_input = input_frame == "world"
        self.learn_first = order == "learn-then-act"
        self.fallback = guard == "fallback"
        r0 = (trajectory.x[0], trajectory.y[0], trajectory.phi[0])
        self.initial_pose = as_rows(r0 if initial_pose is None else initial_pose, B, 3, "initial_pose")
        if noise is None:
            self.noise = None
        else:
            nz = as_rows(noise, B, 2, "noise")
            self.noise = nz if np.any(nz != 0.0) else None
        self.seeds = np.broadcast_to(np.asarray(seeds, dtype=np.int64), (B,)).copy()
        r = robot.wheel_radius
        self.wheel_radii = as_rows((r, r, r, r) if wheel_radii is None else wheel_radii, B, 4, "wheel_radii")
        self.max_pose_jump = as_rows(max_pose_jump, B, 0, "max_pose_jump")
        self.exact = integrator == "exact"
        self.exact_exp = bool(exact_exp)
        self.backend = backend
        if backend == "numba":
            compiled_backend()  # the extra's absence is one clear error here, not deep in a run

    # ------------------------------------------------------------------------------------
    #: Rollouts advanced together at most: a larger batch runs in blocks of this many, one after
    #: the other, so the per-step arrays stay in the cache (docs/decisions.md#batch-blocks).
    block = 10_000

    #: The per-rollout attributes (rows of length B) a block takes its slice of.
    _PER_ROLLOUT = ("a", "b", "c_v", "c_w", "params", "learning_rate", "weight_bound", "output_bound",
                    "initial_pose", "noise", "seeds", "wheel_radii", "max_pose_jump")

    def run(self, logs: bool = False) -> BatchResult:
        """Run every control step of every rollout; per-step logs only when ``logs`` is true.

        Rollouts are independent (docs/decisions.md#batch-independence), so running them in
        blocks of :attr:`block` gives the same numbers as one pass over all B.
        """
        with np.errstate(all="ignore"):
            if self.B <= self.block:
                return self._run(logs)
            return join_results([self._part(lo, min(lo + self.block, self.B))._run(logs)
                                 for lo in range(0, self.B, self.block)])

    def _part(self, lo: int, hi: int) -> "BatchSimulation":
        """The rollouts lo..hi-1 as a batch of their own."""
        import copy

        part = copy.copy(self)
        part.B = hi - lo
        for name in self._PER_ROLLOUT:
            v = getattr(self, name)
            setattr(part, name, None if v is None else np.ascontiguousarray(v[lo:hi]))
        return part

    def _run(self, logs: bool) -> BatchResult:
        if self.backend == "numba":
            if not logs:
                return self._run_compiled()
            self.exact_exp = True  # the numpy loop with libm's exp: the compiled kernel's numbers, with logs
        return self._run_numpy(logs)

    def _run_compiled(self) -> BatchResult:
        sums, nn, status, fail_step, messages, final = compiled_backend().run_block(self)
        alive = status == 0
        steps = np.where(alive, self.trajectory.steps, fail_step)
        metrics = finish_metrics(self.trajectory.dt, steps, sums, nn, alive)
        return BatchResult(metrics, status, fail_step, messages, final)

    def _run_numpy(self, logs: bool) -> BatchResult:
        # Layout: every per-rollout quantity is a row of length B (structure of arrays), so each
        # numpy call runs over contiguous memory; (m, B) blocks hold m such rows.
        traj, robot, B = self.trajectory, self.robot, self.B
        dt, n = traj.dt, traj.steps
        refs = [(*r, v) for r, v in zip(traj.references(), traj.v.tolist())]  # the 6-tuple ref, then V_d (log)
        st = Rollouts(self.initial_pose)
        meas = BatchMeasurement(self.noise, self.seeds, n, self.max_pose_jump, step_motion(traj))
        ctl = self._controller(logs)
        sums = Sums(B)
        R = self.wheel_radii
        radii = robot.wheel_radius if bool(np.all(R == robot.wheel_radius)) else np.ascontiguousarray(R.T)
        E = np.empty((3, B))  # true world-frame errors ex, ey, ephi of this step
        ME = E if self.noise is None else np.empty((3, B))  # world-frame errors of the measured pose
        Wh = np.empty((4, B))  # commanded wheel speeds FL, FR, RL, RR
        log = StepLog(B) if logs else None
        for k in range(n):
            t = k * dt
            ref = refs[k]
            x, y, phi = st.x, st.y, st.phi
            cph, sph = errors_rows(ref, x, y, phi, E)  # 1. errors of the true pose (the log row, the metrics)
            mp = meas.measure(k, x, y, phi)  # 2. measurement (Simulation.step's)
            bad, msgs = meas.check(k, *mp, st.alive)
            if bad is not None:
                st.fail(bad, POSE_ERROR, k, msgs)
            if self.noise is None:
                mc, ms = cph, sph
            else:
                mc, ms = errors_rows(ref, *mp, ME)
            vx, vy, om = ctl.command(k, t, ref, ME, mc, ms, st)  # 3. controller
            W, aw, wpk = robot.wheel_speeds_rows(vx, vy, om, out=Wh)  # 4. IK with saturation
            sums.add(E, aw, wpk)  # 5. summary metrics of step k
            ctl.add_metrics(robot)
            if logs:
                log.add(t, st, ref, E, cph, sph, (vx, vy, om), W, mp, ctl.log_columns())
            # 6. plant: true radii -> body twist -> SE(2) step (KinematicPlant.step)
            st.move(*kinematic_step_rows(x, y, phi, W, radii, robot.lever, dt, self.exact, cph, sph))
        steps = np.where(st.alive, n, st.fail_step)
        metrics = finish_metrics(dt, steps, sums.totals(), ctl.totals(), st.alive)
        final = np.column_stack([st.x, st.y, st.phi])
        results = (result_logs(self.controller, self.hidden, self.trajectory, self.robot, log.rows, st.alive,
                               st.fail_step, final, st.status) if logs else None)
        return BatchResult(metrics, st.status, st.fail_step, st.messages, final, results)

    def _controller(self, logs: bool):
        """The controller's batch twin: the reference law (and its schedule), the network on top, or
        the feed-forward command."""
        B, ctl = self.B, self.controller
        if ctl == "feedforward":
            return FeedforwardRows(B)
        law = schedule_rows(self.schedule, np.ascontiguousarray(self.a.T), np.ascontiguousarray(self.b.T),
                            self.c_v, self.c_w)
        if ctl == "reference":
            return ReferenceRows(law)
        net = BatchNetwork(self.hidden, self.params, self.learning_rate, self.weight_bound, self.output_bound,
                           exp_libm if self.exact_exp else np.exp)
        return NeuralRows(law, net, self.world_input, self.learn_first, self.fallback, logs)


def batch_from_configs(configs, perturbations=None, trajectory=None, exact_exp: bool = False,
                       backend: str = "numpy") -> BatchSimulation:
    """A :class:`BatchSimulation` of one rollout per config (all sharing :func:`structure_key`)."""
    from mecanum.sim.build import build_robot, build_trajectory

    cfgs = list(configs)
    traj = trajectory if trajectory is not None else build_trajectory(cfgs[0])
    kw = rollout_arrays(cfgs, perturbations, traj)
    return BatchSimulation(traj, build_robot(cfgs[0]), len(cfgs), exact_exp=exact_exp, backend=backend, **kw)
