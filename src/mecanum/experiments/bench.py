"""The benchmark: every (controller, trajectory, profile, scenario[, sensor]) rollout, measured alike.

The sensing axis (``[bench] sensors``, ``--sensors``; default ``truth`` only) runs each rollout
under each ``simulation.sensor``; with the default the rows and ``bench.json`` are as they were
(docs/decisions.md#sensing-bench).

:func:`resolve_matrix` turns the ``[bench]`` section and CLI choices into a :class:`Matrix`;
:func:`run_bench` runs it in this one process and returns a :class:`BenchResult` (rows of
metrics, per-step compute times, failures, and the traced paths the report overlays).
Reports and figures are made from that result by :mod:`mecanum.analysis.report`; nothing here
draws.

Timing (docs/decisions.md#bench-timing): every controller's ``command`` call is timed by
the simulator with ``time.perf_counter_ns`` (``Simulation(time_controller=True)``), after
an untimed warm-up of ``bench.warmup_steps`` steps per controller; rollouts are
interleaved (for each trajectory, profile and scenario, every controller in turn) and the
garbage collector is paused during each rollout (and the objects alive at the start frozen), so all controllers meet the same machine
conditions and the ratios between them hold.

Workers (docs/decisions.md#bench-workers): a matrix of many (trajectory, profile) blocks runs in
one forked worker per core; each worker builds a block's trajectory and runs all its rollouts
(every scenario, sensor and controller in turn, as above), and the rows are put back in matrix
order, so ``bench.json`` is the same whatever the number of workers. Step times are then taken
with every core running rollouts side by side (``meta["workers"]``); ``workers=1`` times them in
this one process as before.
"""

from __future__ import annotations

import contextlib
import gc
import itertools
import math
import os
import platform
import time
from dataclasses import dataclass, field

import numpy as np

from mecanum.analysis.metrics import bench_row_metrics
from mecanum.analysis.order_stats import median_of_ints, percentile_of_ints
from mecanum.config import Config
from mecanum.errors import ConfigError
from mecanum.sim.loop import failure_status

__all__ = ["Matrix", "BenchResult", "auto_workers", "SENSING_KEYS", "QUICK", "TIMING_KEYS", "resolve_matrix", "run_bench", "check_plant", "cpu_model",
           "split_names", "METRIC_KEYS"]

#: The ``--quick`` subset: every selected controller and scenario, both profiles, on the two shortest named paths.
QUICK = {"trajectories": ["circle", "s_curve"], "profiles": ["paper", "arc_length"], "scenarios": ["all"]}
#: Row columns that depend on the machine's timing (everything else is reproducible bit for bit).
TIMING_KEYS = ("step_ns_median", "step_ns_p95")
#: Metric columns of a row (SI units), None in a failure row.
METRIC_KEYS = ("steps", "rms_position_error_m", "max_position_error_m", "max_abs_ephi_rad", "iae_position_m_s",
               "iae_ephi_rad_s", "control_effort_rad", "final_position_error_m", "saturated_fraction")
#: Scenario whose rollouts are traced for the path overlays (if in the matrix; else the first one).
TRACE_SCENARIO = "offset"
_REFS: list = [None, None]  # (the trajectory, its references()) of the last rollout (_rollout)


def split_names(text: str) -> list[str]:
    """``"a, b,c"`` -> ``["a", "b", "c"]`` (the ``[bench]`` fields' comma-separated form)."""
    return [t.strip() for t in text.split(",") if t.strip()]


@dataclass(frozen=True)
class Matrix:
    """The names a bench runs over, in order."""

    controllers: list
    trajectories: list
    profiles: list
    scenarios: list
    sensors: list = field(default_factory=lambda: ["truth"])

    @property
    def size(self) -> int:
        """Number of rollouts."""
        return (len(self.controllers) * len(self.trajectories) * len(self.profiles) * len(self.scenarios)
                * len(self.sensors))

    @property
    def sensing(self) -> bool:
        """True when the sensing axis is not the default (``truth`` only): rows then name their sensor."""
        return list(self.sensors) != ["truth"]


def resolve_matrix(cfg: Config, controllers=None, trajectories=None, profiles=None, scenarios=None,
                   quick: bool = False, sensors=None) -> Matrix:
    """The matrix from explicit selections (lists of names or groups), else ``--quick``, else ``[bench]``.

    Groups: ``all`` everywhere; ``named`` and ``random`` for trajectories. Unknown names
    raise ConfigError naming the option and the valid choices.
    """
    from mecanum.controllers import CONTROLLERS
    from mecanum.paths import PATHS
    from mecanum.paths.trajectory import TIMING
    from mecanum.sim.scenarios import SCENARIOS

    b = cfg.bench
    q = QUICK if quick else {}
    c = CONTROLLERS.expand(controllers or split_names(b.controllers), "--controllers")
    t = PATHS.expand(trajectories or q.get("trajectories") or split_names(b.trajectories), "--trajectories")
    p = TIMING.expand(profiles or q.get("profiles") or split_names(b.profiles), "--profiles")
    s = SCENARIOS.expand(scenarios or q.get("scenarios") or split_names(b.scenarios), "--scenarios")
    from mecanum.sensors import SENSORS

    z = SENSORS.expand(sensors or split_names(b.sensors), "--sensors")
    for what, names in (("--controllers", c), ("--trajectories", t), ("--profiles", p), ("--scenarios", s),
                        ("--sensors", z)):
        if not names:
            raise ConfigError(f"{what}: selects nothing")
    return Matrix(c, t, p, s, z)


def cpu_model() -> str:
    """The CPU's model name (from /proc/cpuinfo where there is one), with the logical core count."""
    name = ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    name = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    name = name or platform.processor() or platform.machine() or "unknown CPU"
    return f"{name} ({os.cpu_count()} logical cores)"


@dataclass
class BenchResult:
    """Everything a bench measured.

    ``rows``: one dict per rollout (keys ``controller``, ``trajectory``, ``profile``,
    ``scenario``, ``status`` (:data:`mecanum.sim.loop.STATUS`: ok, diverged, pose_error, plant_error), ``failure`` (message or None), the
    :data:`METRIC_KEYS` and :data:`TIMING_KEYS`). ``traces``: ``{trajectory: {"desired":
    (N+1, 2), controller: (N+1, 2) actual x, y}}`` for the named paths under
    ``trace_scenario`` and the first profile. ``meta``: machine, versions, times.
    """

    matrix: Matrix
    rows: list = field(default_factory=list)
    traces: dict = field(default_factory=dict)
    trace_scenario: str = ""
    trace_profile: str = ""
    scenarios: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The ``bench.json`` document (plain JSON types; no NaN); ``matrix.sensors`` only with a sensing axis."""
        matrix = {"controllers": self.matrix.controllers, "trajectories": self.matrix.trajectories,
                  "profiles": self.matrix.profiles, "scenarios": self.matrix.scenarios}
        if self.matrix.sensing:
            matrix["sensors"] = list(self.matrix.sensors)
        return {"schema": 1, "meta": self.meta, "matrix": matrix,
                "scenario_parameters": self.scenarios, "trace_scenario": self.trace_scenario,
                "trace_profile": self.trace_profile, "timing_keys": list(TIMING_KEYS), "rows": self.rows}


def _failure_row(key: tuple, exc: BaseException) -> dict:
    row = dict(zip(("controller", "trajectory", "profile", "scenario"), key))
    msg = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    row.update(status=failure_status(exc), failure=f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__)
    row.update({k: None for k in METRIC_KEYS + TIMING_KEYS})
    return row


def _finite(v: float):
    return float(v) if math.isfinite(v) else None


def _row(key: tuple, result, limit) -> dict:
    m = bench_row_metrics(result)
    pos, w = m["pos"], m["wheels"].max(axis=1)
    fx, fy = result.final_pose[0], result.final_pose[1]
    ns = sorted(result.info["step_ns"].tolist())  # (sorted once: re-sorting a sorted list costs little)
    row = dict(zip(("controller", "trajectory", "profile", "scenario"), key))
    row.update(status="ok", failure=None, steps=m["steps"],
               rms_position_error_m=_finite(m["rms_position_error_m"]),
               max_position_error_m=_finite(m["max_position_error_m"]),
               max_abs_ephi_rad=_finite(m["max_abs_ephi_rad"]),
               iae_position_m_s=_finite(float(pos.sum() * result.dt)),
               iae_ephi_rad_s=_finite(m["iae_ephi_rad"]),
               control_effort_rad=_finite(m["control_effort_rad"]),
               final_position_error_m=None, saturated_fraction=(
                   np.count_nonzero(w >= limit * (1 - 1e-9)) / len(w) if limit is not None and len(w) else 0.0),
               step_ns_median=int(median_of_ints(ns)) if len(ns) else None,
               step_ns_p95=int(percentile_of_ints(ns, 95)) if len(ns) else None)
    return row, fx, fy


def _warm_up(cfg: Config, name: str, trajectory, steps: int) -> None:
    """Untimed-in-the-results steps of controller ``name`` so caches, allocators and solvers are warm."""
    from mecanum.controllers import create
    from mecanum.sim.build import build_simulation

    if steps <= 0 or trajectory is None:
        return
    try:
        sim = build_simulation(cfg, trajectory, create(name, cfg), "nominal", time_controller=True)
        sim.reset(cfg.simulation.seed)
        for _ in range(steps):
            if sim.done:
                sim.reset(cfg.simulation.seed)
            sim.step()
    except Exception:  # noqa: BLE001 - a broken controller shows up as failure rows in the real runs
        pass


def check_plant(cfg: Config) -> None:
    """Raise ConfigError now if the configured plant cannot be built (not one failure row per rollout)."""
    from mecanum.sim.build import build_plant

    build_plant(cfg)


def _trajectory(cfg: Config, name: str, profile: str):
    """The Trajectory of path ``name`` under timing ``profile``, or the exception making it raised
    (recorded as failure rows)."""
    from mecanum.paths import get
    from mecanum.paths.trajectory import make_trajectory
    from mecanum.sim.build import build_robot

    t = cfg.trajectory
    try:
        return make_trajectory(get(name), profile, t.max_speed, t.dt, t.max_accel, robot=build_robot(cfg),
                               zones=t.zones, start_speed=t.start_speed, end_speed=t.end_speed,
                               limit_margin=t.limit_margin)
    except Exception as exc:  # noqa: BLE001 - recorded as failure rows
        return exc


def _wheel_limit(cfg: Config, scenario: str, base_limit):
    """The wheel-speed limit a rollout's saturation is counted against (None: unlimited)."""
    limit = cfg.scenario.max_wheel_speed if scenario == "lag_saturation" else None
    if base_limit is not None:
        limit = base_limit if limit is None else min(limit, base_limit)
    return limit


def _rollout(cfg: Config, key: tuple, traj, limit, keep: bool, sensor: str | None = None):
    """(row, actual path (N+1, 2) if ``keep``) of one timed rollout; a failure but Ctrl-C is a failure row.

    ``sensor``: the sensing axis' name of this rollout (``cfg`` runs it), then the row also holds
    :data:`SENSING_KEYS`; None without a sensing axis."""
    from mecanum.controllers import create
    from mecanum.sim.build import build_simulation

    cname, _, _, scn = key
    try:
        if isinstance(traj, Exception):
            raise traj
        if _REFS[0] is not traj:  # one references() per trajectory object, shared by its block's rollouts: the bench
            _REFS[:] = [traj, traj.references()]  # never changes a trajectory, a rollout only reads them (decisions)
        sim = build_simulation(cfg, traj, create(cname, cfg), scn, time_controller=True, references=_REFS[1])
        gc.disable()
        try:
            result = sim.run(cfg.simulation.seed)
        finally:
            gc.enable()
        row, fx, fy = _row(key, result, limit)
        row["final_position_error_m"] = _finite(math.hypot(traj.x[-1] - fx, traj.y[-1] - fy))
        if sensor is not None:
            _sensing_columns(row, sensor, result)
        return row, np.vstack([np.column_stack([result["x"], result["y"]]), [[fx, fy]]]) if keep else None
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001 - a failing rollout is a row, not a crash
        row = _failure_row(key, exc)
        if sensor is not None:
            _sensing_columns(row, sensor, None)
        return row, None


def _sensor_configs(cfg: Config, sensors) -> dict:
    """{sensor: cfg with ``simulation.sensor`` = it}; sensor settings that cannot work raise ConfigError now."""
    from mecanum.sensors import check

    for sen in sensors:
        check(sen, cfg.sensors, cfg.trajectory.dt)
    return {sen: cfg if sen == cfg.simulation.sensor else cfg.replace(**{"simulation.sensor": sen})
            for sen in sensors}


#: Row columns of the sensing axis (only in a bench whose ``--sensors`` are not truth alone).
SENSING_KEYS = ("sensor", "max_estimate_error_m", "max_estimate_error_rad", "final_drift_m")


def _sensing_columns(row: dict, sensor: str, result) -> None:
    """Add :data:`SENSING_KEYS` to a row: the sensor and its estimate's errors (None in a failure row)."""
    from mecanum.analysis.metrics import estimate_metrics

    m = estimate_metrics(result) if result is not None else {}
    row["sensor"] = sensor
    for k in SENSING_KEYS[1:]:
        row[k] = _finite(m[k]) if k in m else None


def _meta(cfg: Config, started: float) -> dict:
    from mecanum.version import __version__

    return {"cpu": cpu_model(), "python": platform.python_version(), "numpy": np.__version__,
            "platform": platform.platform(), "mecanum": __version__, "plant": cfg.simulation.plant,
            "seed": cfg.simulation.seed, "warmup_steps": cfg.bench.warmup_steps,
            "timer": "time.perf_counter_ns around each controller.command call",
            "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started)),
            "elapsed_s": round(time.time() - started, 3)}


@dataclass
class _Plan:
    """What every (trajectory, profile) block needs; forked workers inherit it."""

    cfg: Config
    matrix: Matrix
    sensed: dict
    base_limit: float | None
    named: set
    trace_scenario: str
    trace_profile: str
    trajectories: dict = field(default_factory=dict)  # already built (the warm-up's)
    warm: object = None  # the trajectory the controllers are warmed up on

    def blocks(self) -> list:
        return list(itertools.product(self.matrix.trajectories, self.matrix.profiles))


def _block(plan: _Plan, tname: str, prof: str) -> tuple[list, dict]:
    """(rows, traces) of one trajectory under one profile: every scenario, then sensor and controller in turn."""
    m = plan.matrix
    traj = plan.trajectories.get((tname, prof))
    traj = _trajectory(plan.cfg, tname, prof) if traj is None else traj
    rows, traces = [], {}
    for scn in m.scenarios:
        keep = tname in plan.named and prof == plan.trace_profile and scn == plan.trace_scenario
        if keep and not isinstance(traj, Exception):
            traces["desired"] = np.column_stack([traj.x, traj.y])
        limit = _wheel_limit(plan.cfg, scn, plan.base_limit)
        for sen, cname in itertools.product(m.sensors, m.controllers):
            row, path = _rollout(plan.sensed[sen], (cname, tname, prof, scn), traj, limit,
                                 keep and sen == m.sensors[0], sen if m.sensing else None)
            if path is not None:
                traces[cname] = path
            rows.append(row)
    return rows, traces


def auto_workers(matrix: Matrix) -> int:
    """Worker processes for ``matrix``: one per core when it has at least 8 (trajectory, profile) blocks and
    200 rollouts (below that the fork and the duplicated warm-up cost more than they save), else 1."""
    from mecanum.analysis.drawing import cores

    blocks = len(matrix.trajectories) * len(matrix.profiles)
    return max(1, min(cores(), blocks)) if blocks >= 8 and matrix.size >= 200 else 1


def run_bench(cfg: Config, matrix: Matrix, progress: bool = True, named_traces=None,
              workers: int | None = None) -> BenchResult:
    """Run every rollout of ``matrix`` with ``cfg``'s robot, timing and scenario parameters.

    A rollout that raises (DivergenceError, PoseError, PlantError, a controller that cannot
    be built, ...) becomes a failure row with its message; KeyboardInterrupt stops the bench.
    ``named_traces``: trajectories whose paths are kept for overlays (default: the named
    paths of :data:`mecanum.paths.NAMED`). ``progress``: show a tqdm bar (on a terminal).
    ``workers``: processes running (trajectory, profile) blocks side by side (default
    :func:`auto_workers`; 1: all in this process); the rows are the same either way.
    """
    from mecanum.paths import NAMED
    from mecanum.sim.build import build_robot
    from mecanum.sim.scenarios import describe

    check_plant(cfg)
    trace_scn = TRACE_SCENARIO if TRACE_SCENARIO in matrix.scenarios else matrix.scenarios[0]
    res = BenchResult(matrix, trace_scenario=trace_scn, trace_profile=matrix.profiles[0], scenarios={
        k: v for k, v in describe(cfg.scenario).items() if k in matrix.scenarios})
    started = time.time()
    plan = _Plan(cfg, matrix, _sensor_configs(cfg, matrix.sensors), build_robot(cfg).max_wheel_speed,
                 set(NAMED if named_traces is None else named_traces), trace_scn, res.trace_profile)
    workers = auto_workers(matrix) if workers is None else max(1, int(workers))
    for pair in plan.blocks():  # the first trajectory that builds warms every controller up
        plan.trajectories[pair] = _trajectory(cfg, *pair)
        if not isinstance(plan.trajectories[pair], Exception):
            break
    plan.warm = next((v for v in plan.trajectories.values() if not isinstance(v, Exception)), None)
    with _blocks(plan, workers) as done:  # the workers are forked before the bar (and its thread) exists
        bar = _progress_bar(matrix.size, progress)
        try:
            for (tname, _), (rows, traces) in zip(plan.blocks(), done):
                if traces:
                    res.traces[tname] = traces
                res.rows += rows
                bar.update(len(rows))
        finally:
            bar.close()
    res.meta = _meta(cfg, started)
    res.meta["workers"] = workers
    return res


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress_bar(total: int, progress: bool):
    """tqdm's bar of the rollouts on a terminal (stderr a TTY, as tqdm's own ``disable=None`` decides), else a
    stand-in that shows nothing: tqdm is then not imported (70 ms before the rollouts start)."""
    import sys

    isatty = getattr(sys.stderr, "isatty", None)
    if not progress or (isatty is not None and not isatty()):
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, desc="bench", unit="run", leave=False)


@contextlib.contextmanager
def _blocks(plan: _Plan, workers: int):
    """An iterator of every block's (rows, traces), in block order: made here, or in ``workers`` processes
    forked on entering (:func:`mecanum.experiments.workers.forked_map`; a pool stopped on leaving)."""
    import functools
    import multiprocessing

    if workers > 1 and "fork" not in multiprocessing.get_all_start_methods():  # pragma: no cover - not Linux
        workers = 1
    if workers == 1:
        _quiet(plan)
        try:
            yield (_block(plan, *pair) for pair in plan.blocks())
        finally:
            gc.unfreeze()
        return
    from mecanum.experiments.workers import forked_map

    pairs = plan.blocks()
    _preload(plan)
    gc.collect()  # and frozen: the workers' own collections do not walk (and copy) the inherited objects
    gc.freeze()
    try:
        with forked_map(lambda i: _block(plan, *pairs[i]), len(pairs), workers,
                        functools.partial(_quiet, plan)) as done:
            yield done
    finally:
        gc.unfreeze()


def _preload(plan: _Plan) -> None:
    """Before the workers fork: one untimed step of every controller here, so what a controller loads once
    (its imports: the MPC's osqp brings scipy.sparse, 0.17 s; lazily built tables) is loaded once and
    inherited, not once in every worker; each worker still makes its whole warm-up (:func:`_quiet`).
    Nothing with ``bench.warmup_steps = 0`` (docs/decisions.md#bench-warm-up)."""
    if plan.cfg.bench.warmup_steps > 0:
        for name in plan.matrix.controllers:
            _warm_up(plan.cfg, name, plan.warm, 1)


def _quiet(plan: _Plan) -> None:
    """Warm every controller up, then freeze what exists: the collections between rollouts stay cheap."""
    for name in plan.matrix.controllers:
        _warm_up(plan.cfg, name, plan.warm, plan.cfg.bench.warmup_steps)
    gc.collect()
    gc.freeze()
