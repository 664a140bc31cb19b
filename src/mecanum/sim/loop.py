"""The closed loop: trajectory -> controller -> robot (IK, saturation) -> plant -> log.

:class:`Simulation` follows Gymnasium's shape: ``reset(seed)`` puts everything at the
start, ``step()`` advances one control period, ``run(seed)`` does the whole trajectory and
returns a :class:`Result`. Rendering is elsewhere (:mod:`mecanum.analysis.figures`).

Each control step k = 0..N-1, at t_k = k dt:

1. the true pose q_k; the sensor's estimate of it (``simulation.sensor``: ``truth`` is q_k itself,
   :mod:`mecanum.sensors`), plus the scenario's seeded measurement noise (if any);
2. the controller maps (k, t_k, measured pose, reference sample k) to a body twist;
3. the robot turns it into wheel speeds by J, scaled together under max_wheel_speed;
4. the plant holds those wheel speeds for dt and returns q_(k+1).

The log row of step k holds the true pose and errors *before* acting, the command, and the
pose the controller was given (``x_meas, y_meas, phi_meas``: the sensor's estimate plus any noise; the
true pose under the ``truth`` sensor without noise; on a held bad pose, the bad measurement as it was,
possibly NaN).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass

import numpy as np

from mecanum.errors import ConfigError, DivergenceError, PlantError, PoseError, RunCancelled
from mecanum.fields import spec
from mecanum.model.geometry import wrap_angle_like_scalar
from mecanum.plants import FIELD_DOC, PLANTS
from mecanum.sensors import FIELD_DOC as SENSOR_DOC
from mecanum.sensors import SENSORS
from mecanum.sensors.truth import TruthSensor
from mecanum.sim.rows import RowLog, stack_flat  # noqa: F401 (stack_flat: where it was)
from mecanum.sim.stepper import advance, pose_error_message, pose_problem

__all__ = ["Simulation", "Result", "simulate", "BASE_COLUMNS", "CANCEL_EVERY", "PoseError", "STATUS",
           "failure_status", "pose_problem", "pose_error_message", "BatchMeasurement", "check_sensor_plant"]


@dataclass(frozen=True)
class SimulationConfig:
    """``[simulation]``: start, plant and integration."""

    initial_pose: list | None = spec(None, "pose", "m, m, rad",
                                     "Start pose [x, y, phi] in the world frame; unset: the path's first sample.",
                                     optional=True)
    plant: str = spec(PLANTS.names()[0], "str", "-", FIELD_DOC, choices=tuple(PLANTS.names()), entry_points=True)
    integrator: str = spec("exact", "str", "-",
                           "Kinematic pose integration: `exact` (SE(2) exponential) or `euler`.",
                           choices=("exact", "euler"))
    seed: int = spec(0, "int", "-", "Seed of every random perturbation in the run.", lo=0, hi=2**63 - 1)
    on_bad_pose: str = spec("stop", "str", "-",
                            "A non-finite or absurd measured pose: `stop` the run with an error naming the step, "
                            "or `hold` (zero wheel speeds for that step, logged as pose_fault).",
                            choices=("stop", "hold"))
    max_pose_jump: float = spec(0.5, "float", "m",
                                "A measured position farther than this plus the step's expected motion (twice the "
                                "trajectory's top speed times dt) from the previous good one counts as absurd.",
                                lo=0, hi=1e6, lo_open=True)
    sensor: str = spec(SENSORS.names()[0], "str", "-", SENSOR_DOC, choices=tuple(SENSORS.names()), entry_points=True)

_INITIAL_POSE_SPEC = SimulationConfig.__dataclass_fields__["initial_pose"].metadata["spec"]

BASE_COLUMNS = ("t", "x", "y", "phi", "x_d", "y_d", "phi_d", "v_d", "omega_d", "vx_d", "vy_d", "ex", "ey", "ephi",
                "exr", "eyr",
                "ephir", "vx_cmd", "vy_cmd", "omega_cmd", "w_fl", "w_fr", "w_rl", "w_rr", "pose_fault",
                "x_meas", "y_meas", "phi_meas")
#: How often (control steps) :meth:`Simulation.run` looks at its ``cancel`` event: one attribute test per
#: block, nothing per step (a 1,000-step run looks 4 times; a cancelled run stops within this many steps).
CANCEL_EVERY = 256


class Result:
    """Every logged signal of one run, as arrays keyed by column name (SI units).

    ``columns`` is the ordered list of names; ``result["ex"]`` is an array of length N (one
    per control step). ``final_pose`` is the true pose after the last step; ``info`` holds
    run facts (guard events, controller name, step compute times in ns when measured).

    Built by the simulator from ``columns`` (names), ``data`` (an (N, len(columns)) float
    array), ``final_pose``, the control period ``dt`` (s), ``info`` and the controller's
    ``robot`` model (used by :meth:`metrics` for the wheel-speed figures).
    """

    def __init__(self, columns, data: np.ndarray, final_pose, dt: float, info: dict | None = None, robot=None):
        self.robot = robot
        self.columns = list(columns)
        self.data = data
        self._index = {c: i for i, c in enumerate(self.columns)}
        self.final_pose = tuple(final_pose)
        self.dt = dt
        self.info = info or {}

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[:, self._index[name]]

    def __contains__(self, name: str) -> bool:
        return name in self._index

    def __len__(self) -> int:
        return len(self.data)

    @property
    def steps(self) -> int:
        """Number of control steps logged."""
        return len(self.data)

    def to_csv(self, path, columns=None, step_column: str | None = None) -> None:
        """Write the chosen columns (default: all) to ``path`` atomically, full float precision.

        ``step_column``: the name of a leading column holding the step index 0..N-1, if wanted.
        """
        from mecanum.io.files import atomic_writer

        cols = list(columns) if columns is not None else self.columns
        idx = [self._index[c] for c in cols]
        with atomic_writer(path) as fh:
            w = csv.writer(fh)
            w.writerow([step_column, *cols] if step_column else cols)
            for k, row in enumerate(self.data[:, idx].tolist()):
                w.writerow([k, *map(repr, row)] if step_column else [repr(v) for v in row])

    def metrics(self) -> dict:
        """Tracking metrics of this run (see :func:`mecanum.analysis.metrics.tracking_metrics`), for its robot."""
        from mecanum.analysis.metrics import tracking_metrics

        return tracking_metrics(self, self.robot)


#: What became of a rollout, one vocabulary for every loop and report: finished, network diverged
#: (guard "stop"), measured pose non-finite or jumped (on_bad_pose "stop"), plant failed.
STATUS = ("ok", "diverged", "pose_error", "plant_error")


def failure_status(exc: BaseException) -> str:
    """The :data:`STATUS` of a rollout that raised ``exc``: ``diverged`` (DivergenceError),
    ``pose_error`` (PoseError), else ``plant_error`` (PlantError, or whatever else a component raised)."""
    if isinstance(exc, DivergenceError):
        return "diverged"
    if isinstance(exc, PoseError):
        return "pose_error"
    return "plant_error"


def step_motion(trajectory) -> float:
    """How far (m) the robot may honestly move in one control step: twice the trajectory's top
    speed times dt (it may run ahead of the reference while catching up). A measured position
    farther than this plus ``simulation.max_pose_jump`` from the previous one is a sensor fault."""
    vx, vy = getattr(trajectory, "vx", None), getattr(trajectory, "vy", None)
    v = np.hypot(vx, vy) if vx is not None and vy is not None else np.abs(np.asarray(trajectory.v))
    top = float(v.max()) if v.size else 0.0
    return 2.0 * top * float(trajectory.dt) if math.isfinite(top) else 0.0


def check_sensor_plant(sensor, plant) -> None:
    """A ConfigError naming ``simulation.sensor`` when the sensor reads wheel encoders the plant lacks."""
    if sensor is not None and getattr(sensor, "uses_wheels", False) and not hasattr(plant, "wheel_angles"):
        raise ConfigError(f"simulation.sensor: {getattr(sensor, 'name', type(sensor).__name__)!r} reads the "
                          f"wheel encoders, but the plant {type(plant).__name__} has no wheel_angles()")


def check_arguments(trajectory, controller, plant, robot, initial_pose, noise):
    """The Python API's checks of :class:`Simulation`'s (and :func:`simulate`'s) arguments: a
    ConfigError naming the argument, as a configuration file's field would be named. Returns
    (initial_pose, noise) normalised (floats; numpy values taken as what they hold)."""
    from mecanum.fields import validate_value

    if not hasattr(trajectory, "references"):  # (the other parts are duck-typed: a test's fake plant has no step)
        raise ConfigError(f"trajectory: must be a Trajectory (mecanum.make_trajectory) (got "
                          f"{type(trajectory).__name__} {trajectory!r:.60})")
    if initial_pose is not None:
        initial_pose = validate_value("initial_pose", initial_pose, _INITIAL_POSE_SPEC)
    if noise is not None:
        try:
            n = np.asarray(noise, dtype=float)
        except (TypeError, ValueError):
            n = np.zeros(0)
        if not (n.shape == (2,) and np.all(np.isfinite(n)) and np.all(n >= 0)):
            raise ConfigError(f"noise: must be (sigma_xy, sigma_phi), two finite numbers >= 0 (m, rad) "
                              f"(got {noise!r:.60})")
        noise = (float(n[0]), float(n[1]))
    return initial_pose, noise


class Simulation:
    """One robot, one controller, one plant, one trajectory.

    Parameters
    ----------
    trajectory : Trajectory
        The sampled reference (N+1 samples, N control steps).
    controller : Controller
        Anything following :class:`mecanum.controllers.base.Controller`.
    plant : Plant
        Anything following :class:`mecanum.plants.base.Plant`.
    robot : Robot
        The controller's model of the robot (IK and wheel-speed saturation).
    initial_pose : (x, y, phi) or None
        Start pose (m, m, rad); None = the trajectory's first sample.
    noise : (sigma_xy, sigma_phi) or None
        Gaussian measurement noise (m, rad), drawn from the run's seeded generator.
    time_controller : bool
        Measure each ``command`` call with ``time.perf_counter_ns`` (``info["step_ns"]``).
    on_bad_pose : {"stop", "hold"}
        A non-finite measured pose, or one farther than ``max_pose_jump`` (m) from the
        previous good one, is never turned into a command: ``stop`` raises PoseError naming
        the step; ``hold`` sends zero wheel speeds for that step and logs ``pose_fault = 1``.
    max_pose_jump : float
        See ``on_bad_pose`` (m): allowed beyond the step's expected motion (:func:`step_motion`).
    sensor : Sensor or None
        What the controller sees (:class:`mecanum.sensors.base.Sensor`); None: the true pose.
        A sensor that ``uses_wheels`` reads the plant's ``wheel_angles()``; it draws from a
        generator spawned from the run's (the run's own stream is left as it was).
    fused : bool
        Let :meth:`run` take the fused loop (:mod:`mecanum.sim.fused`) where it is exact (the same
        numbers, several times faster); False: every step by :meth:`step`.
    references : list or None
        ``trajectory.references()`` made already, for many simulations of one trajectory (a bench block's):
        it is only read, never changed; None: made here.
    """

    def __init__(self, trajectory, controller, plant, robot, initial_pose=None, noise=None,
                 time_controller: bool = False, on_bad_pose: str = "stop", max_pose_jump: float = 0.5,
                 sensor=None, fused: bool = True, references=None):
        initial_pose, noise = check_arguments(trajectory, controller, plant, robot, initial_pose, noise)
        self.trajectory = trajectory
        self.controller = controller
        self.plant = plant
        self.robot = robot
        self.initial_pose = None if initial_pose is None else tuple(initial_pose)
        self.noise = noise
        self.time_controller = time_controller
        self.hold_on_bad_pose = on_bad_pose == "hold"
        self.motion = step_motion(trajectory)  # the jump test scales with what the trajectory asks
        self.max_jump2 = (float(max_pose_jump) + self.motion) ** 2
        self.sensor = sensor
        self.fused = fused
        check_sensor_plant(sensor, plant)
        self._good = None
        # the controllers' 6-tuples (x_d, y_d, phi_d, vx_d, vy_d, Omega_d)
        self._refs = trajectory.references() if references is None else references
        self._speeds = trajectory.v.tolist()  # V_d, for the log
        self.k = 0
        self.pose = (0.0, 0.0, 0.0)
        self.measured = self.pose  # the last measured pose (m, m, rad)
        self._rng = None  # (rng: default_rng(0) until the first reset, made when first asked for)
        self._ns: list[int] = []

    @property
    def rng(self) -> np.random.Generator:
        """The run's generator: ``default_rng(seed)`` of the last :meth:`reset`; before any, ``default_rng(0)``,
        made when first used (a bench rollout resets first: 30 us a simulation not spent)."""
        if self._rng is None:
            self._rng = np.random.default_rng(0)
        return self._rng

    @rng.setter
    def rng(self, rng) -> None:
        self._rng = rng

    def reset(self, seed: int = 0):
        """Reset controller, plant and noise generator; return the initial true pose."""
        self.rng = np.random.default_rng(seed)
        r0 = self._refs[0]
        start = self.initial_pose if self.initial_pose is not None else (r0[0], r0[1], r0[2])
        self.controller.reset(self.trajectory, self.robot)
        self.pose = tuple(self.plant.reset(start, self.rng))
        if type(self.sensor) is TruthSensor:  # it draws nothing: the spawn's count only, not the child generator
            self.rng.bit_generator.seed_seq.spawn(1)  # (what Generator.spawn counts: later spawns' seeds stay)
            self.sensor.reset(self.pose)
        elif self.sensor is not None:
            self.sensor.reset(self.pose, self.rng.spawn(1)[0])
        self._good = None
        self._ns = []
        self.k = 0
        return self.pose

    @property
    def done(self) -> bool:
        """True once all N control steps are taken."""
        return self.k >= len(self._refs) - 1

    def step(self):
        """One control step; returns (log row as a tuple, new true pose). (The step's code is
        :func:`mecanum.sim.stepper.advance`, which :meth:`run` also uses for blocks of steps.)"""
        return tuple(advance(self, 1)), self.pose

    def run(self, seed: int = 0, cancel=None) -> Result:
        """Reset with ``seed`` and run every control step; return the :class:`Result`.

        ``cancel``: None, or an object with ``is_set()`` (a ``threading.Event``) looked at every
        :data:`CANCEL_EVERY` steps; once set, the run raises RunCancelled naming the step.
        Raises DivergenceError (network guard), PoseError (non-finite measurement) or
        PlantError (physics divergence), each naming the step.
        """
        from mecanum.sim.fused import plan

        self.reset(seed)
        cols = BASE_COLUMNS + tuple(self.controller.log_columns) + tuple(getattr(self.plant, "log_columns", ()))
        n = len(self._refs) - 1

        def look(k0: int) -> None:  # at the start of each block of CANCEL_EVERY steps
            if cancel is not None and cancel.is_set():
                raise RunCancelled(f"simulation: cancelled at step {k0} of {n}", step=k0, t=k0 * self.trajectory.dt)

        loop = plan(self) if self.fused else None
        if loop is None:
            log = RowLog(n, len(cols))  # the rows' values, packed row by row
            for k0 in range(0, n, CANCEL_EVERY):  # the steps in blocks: one look at ``cancel`` per block
                look(k0)
                advance(self, min(CANCEL_EVERY, n - k0), log)
            data = log.array()
        else:
            data = loop.assemble(cols, *loop.run(self.step, look, CANCEL_EVERY))
        info = {"controller": getattr(self.controller, "name", type(self.controller).__name__),
                "guard_events": list(getattr(self.controller, "guard_events", [])),
                "pose_faults": np.flatnonzero(data[:, BASE_COLUMNS.index("pose_fault")]).tolist() if len(data) else []}
        if self.time_controller:
            info["step_ns"] = np.asarray(self._ns, dtype=np.int64)
        if self.sensor is not None:
            info["sensor"] = getattr(self.sensor, "name", type(self.sensor).__name__)
        info["fused_steps"] = 0 if loop is None else loop.count
        return Result(cols, data, self.pose, self.trajectory.dt, info, self.robot)


def noise_source(noise, seeds, n_steps: int, block: int = 64):
    """(indices of the noisy rollouts, a function k -> (B, 3) standard normals of step k, zeros for
    rollouts without noise), for ``noise`` (B, 2) sigmas and ``seeds`` (B,) ints.

    Each noisy rollout owns ``default_rng(seed)`` and draws 3 numbers per step in order,
    as the single loop does; drawn in blocks of steps to keep Python calls few.
    """
    noisy = np.flatnonzero((noise[:, 0] != 0.0) | (noise[:, 1] != 0.0))
    gens = [np.random.default_rng(int(seeds[i])) for i in noisy]
    buf = np.zeros((block, len(seeds), 3))
    state = {"start": -block}

    def draw(k):
        if k >= state["start"] + block:
            state["start"] = k
            m = min(block, n_steps - k)
            for j, i in enumerate(noisy):
                buf[:m, i, :] = gens[j].standard_normal((m, 3))
        return buf[k - state["start"]]

    return noisy, draw


class BatchMeasurement:
    """The measurement of :meth:`Simulation.step` (:func:`mecanum.sim.stepper.advance`) for B rollouts
    with ``on_bad_pose = "stop"``.

    ``noise`` (B, 2) sigmas (sigma_xy, sigma_phi) or None, ``seeds`` (B,) ints (each noisy
    rollout draws from ``default_rng(seed)`` as ``Simulation.run(seed)``), ``n_steps`` the
    steps to be drawn, ``max_pose_jump`` (B,) m. :meth:`measure` gives the measured pose rows,
    :meth:`check` the rollouts whose measurement must stop them, with the single loop's messages.
    """

    def __init__(self, noise, seeds, n_steps: int, max_pose_jump, motion: float = 0.0):
        self.noise = noise
        if noise is not None:
            noisy, self._draw = noise_source(noise, seeds, n_steps)
            self._sxy, self._sphi = noise[:, 0].copy(), noise[:, 1].copy()
            self._mask = np.zeros(len(noise), dtype=bool)
            self._mask[noisy] = True
            self._all_noisy = bool(self._mask.all())
        self.motion = motion  # (:func:`step_motion` of the trajectory, as the single loop)
        self.jump2 = (max_pose_jump + motion) ** 2  # (as the single loop: (float(max_pose_jump) + motion) ** 2)
        self._good = None

    def measure(self, k: int, x, y, phi):
        """The measured pose rows (x, y, phi) of step k for the true pose rows."""
        if self.noise is None:
            return x, y, phi
        z = self._draw(k)
        mx = x + self._sxy * z[:, 0]
        my = y + self._sxy * z[:, 1]
        mph = wrap_angle_like_scalar(phi + self._sphi * z[:, 2])
        if not self._all_noisy:  # rollouts without noise see the true pose, not re-wrapped
            mx = np.where(self._mask, mx, x)
            my = np.where(self._mask, my, y)
            mph = np.where(self._mask, mph, phi)
        return mx, my, mph

    def check(self, k: int, mx, my, mph, alive):
        """(mask of the ``alive`` rollouts whose measurement is non-finite or jumped farther than
        max_pose_jump from the previous one, {rollout: PoseError message}), or (None, {})."""
        fin = None
        if not math.isfinite(mx.sum() + my.sum() + mph.sum()):
            fin = np.isfinite(mx) & np.isfinite(my) & np.isfinite(mph)
        prev = self._good
        if prev is not None:
            ddx = mx - prev[0]
            ddy = my - prev[1]
            jumped = ddx * ddx + ddy * ddy > self.jump2
            if jumped.any():
                fin = ~jumped if fin is None else fin & ~jumped
        self._good = (mx, my)
        if fin is None or fin[alive].all():
            return None, {}
        bad = ~fin & alive
        msgs = {}
        for i in np.flatnonzero(bad).tolist():
            good = None if prev is None else (prev[0][i], prev[1][i])
            problem = pose_problem(mx[i], my[i], mph[i], good, self.jump2[i], self.motion)
            msgs[i] = pose_error_message(k, mx[i], my[i], mph[i], problem)
        return bad, msgs


def simulate(trajectory, controller, plant=None, robot=None, initial_pose=None, noise=None, seed: int = 0,
             time_controller: bool = False, sensor=None) -> Result:
    """Run one closed loop and return its :class:`Result`.

    ``trajectory`` and ``controller`` as for :class:`Simulation`; ``plant`` defaults to the
    kinematic plant of ``robot`` (default: the paper's robot); ``initial_pose``, ``noise`` and
    ``time_controller`` and ``sensor`` as for :class:`Simulation`; ``seed`` seeds the run's random generator.
    """
    from mecanum.plants.kinematic import KinematicPlant
    from mecanum.model.robot import Robot

    if controller is None:
        raise ConfigError("controller: must be a controller object with .command (got NoneType None)")
    robot = robot or Robot()
    plant = plant or KinematicPlant(robot)
    return Simulation(trajectory, controller, plant, robot, initial_pose, noise, time_controller,
                      sensor=sensor).run(seed)


__all__ += ["DivergenceError", "PlantError"]
