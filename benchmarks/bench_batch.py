"""Batch simulator benchmark: 10,000 rollouts of the default paper run, against the single loop.

    python benchmarks/bench_batch.py [--rollouts 10000] [--baseline 20] [--path NAME]

Targets (issue 7): 10,000 rollouts of the default run (kinematic plant, the paper's network,
summary metrics only) in <= 2 s; >= 50x faster per rollout than the single-robot simulator
in a loop (measured here, in the same run, on --baseline rollouts); peak memory of the
10,000-rollout run <= 1 GB (tracemalloc, in a separate run so its bookkeeping does not
slow the timed one). Wall and CPU times are both printed: on a shared machine the CPU
time of this process is the steadier figure. Best of --repeats timed runs.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import time
import tracemalloc

import numpy as np

import mecanum
from mecanum.batch import BatchSimulation, rollout_arrays
from mecanum.config import ConfigError, config_from_dict
from mecanum.experiment import build_robot, build_trajectory, run_config


def _config(path: str | None):
    """The default paper run; the named path instead when asked (or when the default is missing)."""
    if path:
        return config_from_dict({"trajectory": {"path": path}}), path
    try:
        cfg = config_from_dict({})
        build_trajectory(cfg)
        return cfg, "default"
    except (ConfigError, OSError):  # the default path's data not present in this checkout
        return config_from_dict({"trajectory": {"path": "circle"}}), "circle (default path missing)"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rollouts", type=int, default=10_000)
    ap.add_argument("--baseline", type=int, default=20, help="single-loop rollouts timed for the ratio")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--path", default=None, help="a named path instead of the default")
    a = ap.parse_args(argv)
    cfg, label = _config(a.path)
    traj = build_trajectory(cfg)
    robot = build_robot(cfg)
    B = a.rollouts
    print(f"mecanum {mecanum.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    print(f"run: path {label}, {traj.steps} steps, controller {cfg.controller.type}, kinematic plant")

    kw = rollout_arrays([cfg], None, traj)  # one rollout's settings, broadcast to all B

    def make():
        return BatchSimulation(traj, robot, B, **{k: (v[0] if isinstance(v, list) else v) for k, v in kw.items()})

    walls, cpus = [], []
    for _ in range(a.repeats):
        sim = make()
        t0, c0 = time.perf_counter(), time.process_time()
        res = sim.run()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    assert (res.status == 0).all()
    wall, cpu = min(walls), min(cpus)
    per_batch = wall / B

    singles = []
    for i in range(a.baseline):
        t0 = time.perf_counter()
        single = run_config(cfg, trajectory=traj)
        singles.append(time.perf_counter() - t0)
    per_single = statistics.median(singles)
    diff = abs(res.metrics["max_position_error_m"][0] - single.metrics()["max_position_error_m"])

    tracemalloc.start()
    make().run()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB -> MB on Linux

    print(f"batch, {B} rollouts:        wall {wall:7.3f} s (median {statistics.median(walls):.3f}), "
          f"cpu {cpu:7.3f} s   target <= 2 s")
    print(f"batch, per rollout:           {1e6 * per_batch:9.1f} us")
    print(f"single loop, per rollout:     {1e6 * per_single:9.1f} us   (median of {a.baseline})")
    print(f"speed-up per rollout:         {per_single / per_batch:9.1f} x   target >= 50 x")
    print(f"peak memory ({B} rollouts):  {peak / 2**20:9.1f} MB traced by tracemalloc, process max RSS "
          f"{rss:.0f} MB   target <= 1024 MB")
    print(f"batch vs single, max position error: |diff| = {diff:.2e} m")


if __name__ == "__main__":
    main()
