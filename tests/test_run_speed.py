"""Where `mecanum run` and `mecanum bench` spend their wall time (issue 19): start-up imports, figure processes."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from mecanum.paths.scalar_min import minimize_bounded


def _scipy_bounded(f, lo, hi, xatol):
    optimize = pytest.importorskip("scipy.optimize")
    r = optimize.minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": xatol})
    return float(r.x), float(r.fun)


@pytest.mark.parametrize("case", range(40))
def test_bounded_minimisation_is_scipys_bit_for_bit(case):
    rng = np.random.default_rng(case)
    c, w, k = rng.normal(size=3)
    lo = float(rng.uniform(-3, 1))
    hi = lo + float(rng.choice([1e-9, 1e-3, 0.5, 4.0]))
    funcs = [lambda v: (v - c) ** 2, lambda v: math.cos(3 * v + w) + 0.1 * v * v,
             lambda v: abs(v - c) + k * 1e-3 * v, lambda v: (v - c) ** 4 - w * v, lambda v: 1.0]
    f = funcs[case % len(funcs)]
    xatol = [1e-5, 1e-12][case % 2]
    assert minimize_bounded(f, lo, hi, xatol=xatol) == _scipy_bounded(f, lo, hi, xatol)


def test_cusp_refinement_is_scipys_on_a_curve():
    from mecanum.paths import get

    curve = get("random_03")
    f = lambda v: float(np.sum(np.atleast_2d(curve.derivative(v, 1)) ** 2))  # noqa: E731
    for lo, hi in ((0.0, 0.01), (0.31, 0.33), (0.99, 1.0)):
        assert minimize_bounded(f, lo, hi, xatol=1e-12) == _scipy_bounded(f, lo, hi, 1e-12)


def test_a_run_starts_without_scipy_optimize():
    """The default trajectory, simulation and (cached) comparison import neither scipy.optimize nor pyplot."""
    code = ("import sys; from mecanum.config import Config; from mecanum.sim.build import build_trajectory, run_config;"
            "cfg = Config(); run_config(cfg, trajectory=build_trajectory(cfg));"
            "print(sorted(m for m in ('scipy.optimize', 'matplotlib.pyplot') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_the_package_and_the_command_line_import_lazily():
    """`import mecanum` and `import mecanum.cli` import neither numpy nor importlib.metadata, building the
    parser does not look the version up (its sub-commands' options do import numpy: the plant and timing
    registries, docs/decisions.md#lazy-package); the public names still resolve, list and stay the same."""
    code = ("import sys, mecanum, mecanum.cli; heavy = ('numpy', 'importlib.metadata');"
            "print(sorted(m for m in heavy if m in sys.modules)); mecanum.cli.build_parser();"
            "print('importlib.metadata' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split("\n")[:2] == ["[]", "False"]
    import mecanum
    from mecanum.sim.loop import Simulation
    from mecanum.version import __version__

    assert mecanum.Simulation is Simulation and mecanum.__version__ == __version__
    assert set(mecanum.__all__) <= set(dir(mecanum))
    assert all(getattr(mecanum, name) is not None for name in mecanum.__all__)
    with pytest.raises(AttributeError, match="no attribute 'simulation'"):
        mecanum.simulation  # noqa: B018


def test_version_option_prints_the_installed_version():
    from mecanum.version import __version__

    out = subprocess.run([sys.executable, "-m", "mecanum", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout == f"mecanum {__version__}\n" and out.stderr == ""


def _forks(argv) -> str:
    """``main(argv)``'s exit status and, for each DrawingProcess forked, whether numpy was imported then
    (as "0 [False]"), from a fresh interpreter."""
    code = ("import sys; import mecanum.analysis.drawing as d; seen = []; init = d.DrawingProcess.__init__\n"
            "def spy(self, *a, **k):\n    seen.append('numpy' in sys.modules); init(self, *a, **k)\n"
            "d.DrawingProcess.__init__ = spy\nfrom mecanum.cli import main\n"
            f"code = main({list(argv)!r})\n"
            "print(code, seen)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    return out.strip().splitlines()[-1]


def test_run_forks_its_drawing_process_before_the_library_is_imported(tmp_path):
    """`mecanum run` (through main) forks one figure process, before numpy is imported, and draws with it."""
    assert _forks(["run", "--no-compare", "--no-animation", "--out", str(tmp_path / "r")]) == "0 [False]"
    assert (tmp_path / "r" / "fig06_errors.png").is_file()


@pytest.mark.parametrize("argv", [["run", "--no-figures"], ["run", "--no-fig"], ["run", "-h"], ["run", "--help"]])
def test_no_figure_process_is_forked_for_a_run_without_figures(argv):
    from mecanum.cli.run import prefork

    assert prefork(argv) is None


def test_an_unused_early_figure_process_is_stopped(tmp_path, capsys, monkeypatch):
    """A bad configuration after the early fork: exit 2, the figure process stopped and reaped."""
    from mecanum.analysis import drawing
    from mecanum.cli import main

    if drawing.cores() < 2:
        pytest.skip("one core: no figure process is forked")
    made = []
    init = drawing.DrawingProcess.__init__

    def spy(self, *a, **k):
        init(self, *a, **k)
        made.append(self)
    bad = tmp_path / "bad.toml"
    bad.write_text("[trajectory]\ndt = -1\n")
    monkeypatch.setattr(drawing.DrawingProcess, "__init__", spy)
    assert main(["run", "--config", str(bad), "--out", str(tmp_path / "r")]) == 2
    assert "trajectory.dt" in capsys.readouterr().err
    assert len(made) == 1 and made[0].pid is not None
    with pytest.raises(ChildProcessError):
        os.waitpid(made[0].pid, os.WNOHANG)


# --- the drawing process: forked before the data exists, matplotlib imported there once --------------
def _jobs_into(out, res, traj, robot):
    from mecanum.analysis.figures import run_figure_jobs

    return run_figure_jobs(res, traj, out, robot)[2:5]


def _bad_jobs(out):
    def bad():
        raise ValueError("injected in the drawing process")
    return [("ok", (out / "ok").touch), ("bad", bad)]


@pytest.fixture(scope="module")
def default_run():
    from mecanum.config import load_config
    from mecanum.sim.build import build_robot, build_trajectory, run_config

    cfg = load_config()
    traj = build_trajectory(cfg)
    return run_config(cfg, trajectory=traj), traj, build_robot(cfg)


def test_drawing_process_draws_the_sequential_files(tmp_path, default_run):
    from mecanum.analysis.drawing import DrawingProcess

    res, traj, robot = default_run
    (tmp_path / "seq").mkdir()
    (tmp_path / "proc").mkdir()
    names = [n for n, draw in _jobs_into(tmp_path / "seq", res, traj, robot) if not draw()]
    with DrawingProcess(helpers=1) as d:
        assert d.pid is not None
        d.start(_jobs_into, tmp_path / "proc", res, traj, robot)
        assert d.finish() == names
    for n in names:
        assert (tmp_path / "seq" / n).read_bytes() == (tmp_path / "proc" / n).read_bytes(), n


def test_drawing_process_failure_reaches_the_caller(tmp_path):
    from mecanum.analysis.drawing import DrawingProcess

    with DrawingProcess(preload=(), helpers=1) as d:
        d.start(_bad_jobs, tmp_path)
        with pytest.raises(ValueError, match="injected in the drawing process"):
            d.finish()
    with pytest.raises(ChildProcessError):
        os.waitpid(d.pid, os.WNOHANG)  # reaped


def test_drawing_process_never_started_is_stopped_and_reaped(tmp_path):
    from mecanum.analysis.drawing import DrawingProcess

    with pytest.raises(RuntimeError, match="the run failed"):
        with DrawingProcess(helpers=1) as d:  # (a helper asked for: the process exists on any machine)
            raise RuntimeError("the run failed")
    assert d.pid is not None
    with pytest.raises(ChildProcessError):
        os.waitpid(d.pid, os.WNOHANG)


def _slow_jobs(out):
    import time

    time.sleep(30)  # the run fails while this draws
    return []


def test_drawing_process_started_then_the_run_fails_is_stopped_and_reaped(tmp_path):
    import time

    from mecanum.analysis.drawing import DrawingProcess

    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match="the run failed"):
        with DrawingProcess(preload=(), helpers=1) as d:
            d.start(_slow_jobs, tmp_path)
            raise RuntimeError("the run failed")
    assert time.monotonic() - t0 < 20  # stopped, not waited for
    with pytest.raises(ChildProcessError):
        os.waitpid(d.pid, os.WNOHANG)


def test_drawing_process_without_helpers_draws_here(tmp_path):
    from mecanum.analysis.drawing import DrawingProcess

    with DrawingProcess(helpers=0) as d:
        assert d.pid is None
        d.start(_bad_jobs, tmp_path)
        with pytest.raises(ValueError, match="injected"):
            d.finish()
    assert (tmp_path / "ok").exists()


# --- the bench's workers: the same rows in the same order, whatever their number ----------------------
def test_bench_workers_give_the_one_process_rows():
    from mecanum.config import load_config
    from mecanum.experiments.bench import TIMING_KEYS, auto_workers, resolve_matrix, run_bench

    cfg = load_config()
    m = resolve_matrix(cfg, ["reference", "feedforward"], ["circle", "s_curve", "line_turn", "random_00"],
                       ["paper", "arc_length"], ["nominal", "offset"])
    assert auto_workers(m) == 1  # 64 rollouts: not worth a pool
    one = run_bench(cfg, m, progress=False, workers=1)
    two = run_bench(cfg, m, progress=False, workers=2)
    assert (one.meta["workers"], two.meta["workers"]) == (1, 2)
    strip = [{k: v for k, v in r.items() if k not in TIMING_KEYS} for r in one.rows]
    assert strip == [{k: v for k, v in r.items() if k not in TIMING_KEYS} for r in two.rows]
    assert all(r["step_ns_median"] for r in two.rows)
    assert list(one.traces) == list(two.traces)
    for name, tr in one.traces.items():
        assert list(tr) == list(two.traces[name])
        for key, xy in tr.items():
            assert np.array_equal(xy, two.traces[name][key])


def test_bench_report_from_its_drawing_process_is_the_regenerated_one(tmp_path, monkeypatch, capsys):
    """`mecanum bench` draws its report in the process it forked at the start; the files are those that
    `mecanum bench --report` (drawn here) makes of the same bench.json, byte for byte."""
    import shutil

    from mecanum.analysis import drawing
    from mecanum.cli import main

    made = []
    init = drawing.DrawingProcess.__init__

    def spy(self, *a, **k):
        init(self, *a, **k)
        made.append(self)
    monkeypatch.setattr(drawing.DrawingProcess, "__init__", spy)
    out = tmp_path / "b"
    assert main(["bench", "--controllers", "reference", "nn", "--trajectories", "circle", "default", "--profiles",
                 "paper", "--scenarios", "nominal", "offset", "--out", str(out)]) == 0
    assert len(made) == 1 and made[0]._conn is None  # used and reaped
    again = tmp_path / "again"
    shutil.copytree(out, again)
    shutil.rmtree(again / "figures")
    (again / "report.md").unlink()
    assert main(["bench", "--report", str(again)]) == 0
    names = sorted(f.name for f in (out / "figures").iterdir())
    assert names == sorted(f.name for f in (again / "figures").iterdir()) and len(names) >= 4
    for n in names:
        assert (out / "figures" / n).read_bytes() == (again / "figures" / n).read_bytes(), n
    assert (out / "report.md").read_bytes() == (again / "report.md").read_bytes()


def test_bench_forks_its_drawing_process_before_the_library_is_imported(tmp_path):
    """`mecanum bench` (through main) forks its figure process before numpy is imported, and draws the report
    with it."""
    assert _forks(["bench", "--controllers", "reference", "--trajectories", "circle", "--profiles", "paper",
                   "--scenarios", "offset", "--out", str(tmp_path / "b")]) == "0 [False]"
    assert (tmp_path / "b" / "figures" / "paths_circle.png").is_file()


@pytest.mark.parametrize("argv", [["bench", "--report", "b"], ["bench", "--rep=b"], ["bench", "-h"],
                                  ["bench", "--help"]])
def test_no_figure_process_is_forked_for_a_bench_that_draws_here_or_not_at_all(argv):
    from mecanum.cli.bench import prefork

    assert prefork(argv) is None


def test_bench_workers_option_is_checked(tmp_path):
    r = subprocess.run([sys.executable, "-m", "mecanum", "bench", "--quick", "--workers", "0", "--out",
                        str(tmp_path / "b")], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip() == "mecanum: error: --workers: must be at least 1 (got 0)"
    assert not (tmp_path / "b").exists()


def _start_noting(queue):
    queue.put(os.getpid())


def _crash_on_two(i):
    if i == 2:
        os._exit(1)  # a worker killed mid-block (out of memory, a segfault): the pool replaces it silently
    return i


def test_a_dead_bench_worker_fails_instead_of_hanging():
    import multiprocessing

    from mecanum.experiments.workers import watched as _watched

    ctx = multiprocessing.get_context("fork")
    started = ctx.SimpleQueue()
    pool = ctx.Pool(2, initializer=_start_noting, initargs=(started,))
    try:
        with pytest.raises(OSError, match="a worker process ended unexpectedly") as err:
            list(_watched(pool.imap(_crash_on_two, range(6), chunksize=1), started, 2, poll=0.2))
        import errno

        assert err.value.errno == errno.ECHILD  # the CLI's environment errors: one line, exit 2
    finally:
        pool.terminate()
        pool.join()
    healthy = ctx.Pool(2, initializer=_start_noting, initargs=(ctx.SimpleQueue(),))
    try:
        assert list(_watched(healthy.imap(abs, range(-3, 3), chunksize=1), ctx.SimpleQueue(), 2)) == [3, 2, 1, 0, 1, 2]
    finally:
        healthy.terminate()
        healthy.join()
