"""Writing a run's results: metrics.json, log.csv, weights.csv, config.toml, figures; the summary.

Everything is written into a staging folder and published at the end (io.staged_output):
a run that fails midway leaves nothing new in the output folder.
"""

from __future__ import annotations



from mecanum.analysis.metrics import PAPER_BOUNDS, format_table, tracking_metrics

__all__ = ["write_run", "run_metrics", "print_summary", "figure_jobs", "LOG_EXCLUDE_PREFIXES"]

#: Columns kept out of log.csv (they go to weights.csv).
LOG_EXCLUDE_PREFIXES = ("W1_", "b1_", "W2_", "b2_")


def run_metrics(cfg, result, robot, comparison_rows=()) -> dict:
    """metrics.json's content: the run's metrics, the paper's bounds, pass/fail, and the comparison."""
    m = tracking_metrics(result, robot)
    m["controller"] = result.info.get("controller")
    m["paper_bounds"] = dict(PAPER_BOUNDS)
    m["within_paper_bounds"] = {k: bool(m[k] <= v) for k, v in PAPER_BOUNDS.items()
                                if k in m and k != "steps"}
    m["steps_within_5pct_of_paper"] = bool(abs(m["steps"] - PAPER_BOUNDS["steps"]) <= 0.05 * PAPER_BOUNDS["steps"])
    if comparison_rows:
        keep = ("max_abs_ex_m", "max_abs_ey_m", "max_abs_ephi_rad", "rms_ex_m", "rms_ey_m", "rms_ephi_rad",
                "rms_position_error_m", "max_position_error_m", "control_effort_rad")
        m["comparison"] = {label: {k: mm[k] for k in keep} for label, mm in comparison_rows}
    return m


#: A run's figures from the costliest to the cheapest (CPU of each, measured on the default run: the
#: animation 0.55 s, these 0.27 down to 0.13 s); figures not named here come after them, in file order.
COSTLIEST_FIRST = ("animation.gif", "fig10_", "fig06_", "fig07_", "fig09_", "fig08_", "fig03_", "fig13_",
                   "fig11_", "fig12_", "fig04_", "fig05_")


def figure_jobs(result, traj, out, robot, animation: bool = True) -> list:
    """A run's figure jobs (name, zero-argument drawing function) into folder ``out``, the costliest
    first (:data:`COSTLIEST_FIRST`): the processes that share them take the next one as they finish,
    so the big ones start early and the small ones fill the end (no process idles at the end)."""
    from functools import partial

    from mecanum.analysis import figures as fig

    jobs = fig.run_figure_jobs(result, traj, out, robot)
    if animation:
        jobs.insert(0, ("animation.gif", partial(fig.save_animation, result, traj, out / "animation.gif", robot)))

    def rank(job):
        return next((i for i, p in enumerate(COSTLIEST_FIRST) if job[0].startswith(p)), len(COSTLIEST_FIRST))
    return sorted(jobs, key=rank)  # (stable: the unnamed keep their file order)


def write_run(out, cfg, result, traj, comparison_rows, robot, figures: bool = True, animation: bool = True,
              drawing=None):
    """Write every output of a run into ``out``; returns the file names written.

    ``comparison_rows``: (label, metrics) pairs, or a function returning them; a function is
    called while other processes already draw the figures (:mod:`mecanum.analysis.drawing`).
    ``drawing``: a :class:`~mecanum.analysis.drawing.DrawingProcess` forked earlier (it has
    imported matplotlib meanwhile); without one, one is forked here.
    """
    import contextlib

    from mecanum.sim.build import write_config
    from mecanum.io import jsonout
    from mecanum.io.files import atomic_writer, staged_output

    written = []
    with staged_output(out) as stage, contextlib.ExitStack() as stack:
        if figures:
            from mecanum.analysis.drawing import DrawingProcess

            draw = stack.enter_context(drawing or DrawingProcess())
            draw.start(figure_jobs, result, traj, stage, robot, animation)
        rows = comparison_rows() if callable(comparison_rows) else comparison_rows
        m = run_metrics(cfg, result, robot, rows)
        with atomic_writer(stage / "metrics.json") as fh:
            jsonout.dump(m, fh, indent=2, sort_keys=True)  # strict JSON: a non-finite metric is null
            fh.write("\n")
        log_cols = [c for c in result.columns if not c.startswith(LOG_EXCLUDE_PREFIXES)]
        result.to_csv(stage / "log.csv", log_cols)
        if getattr(cfg.trajectory, "pathplanner", None):  # event markers: a `marker` column
            from mecanum.formats.pathplanner import add_marker_column, marker_steps

            add_marker_column(stage / "log.csv", marker_steps(cfg.trajectory.pathplanner, traj))
        written += ["metrics.json", "log.csv"]
        wcols = [c for c in result.columns if c.startswith(LOG_EXCLUDE_PREFIXES)]
        if wcols:
            result.to_csv(stage / "weights.csv", wcols, step_column="step")
            written.append("weights.csv")
        write_config(cfg, stage / "config.toml")
        written.append("config.toml")
        if figures:
            names = draw.finish()
            written += sorted(n for n in names if n != "animation.gif")  # the figures in file order,
            written += [n for n in names if n == "animation.gif"]  # then the animation
    return written


def print_summary(cfg, result, comparison, sim_seconds: float) -> None:
    """Print this run's figures beside the paper's bounds, and the comparison table."""
    m = result.metrics()
    name = f"this run ({result.info.get('controller')})"
    print(format_table([(name, m)], PAPER_BOUNDS))
    ok = all([m["max_abs_ex_m"] <= PAPER_BOUNDS["max_abs_ex_m"], m["max_abs_ey_m"] <= PAPER_BOUNDS["max_abs_ey_m"],
              m["max_abs_ephi_rad"] <= PAPER_BOUNDS["max_abs_ephi_rad"]])
    print(f"within the paper's error bounds: {'yes' if ok else 'NO'}; simulation {1e3 * sim_seconds:.1f} ms "
          f"for {m['steps']} steps")
    if "max_abs_dvx_mps" in m:
        print(f"network - reference command: max |dVx| {1e3 * m['max_abs_dvx_mps']:.3f} mm/s (paper 1.1), "
              f"max |dVy| {1e3 * m['max_abs_dvy_mps']:.3f} mm/s (paper 0.9), max |dOmega| "
              f"{1e3 * m['max_abs_domega_radps']:.3f} mrad/s (paper 0.54), max wheel-speed error "
              f"{m['max_abs_wheel_speed_error_radps']:.4f} rad/s (paper 0.05)")
    if comparison:
        print("\nOn the same path:")
        print(format_table([(label, r.metrics()) for label, r in comparison]))
