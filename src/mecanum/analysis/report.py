"""The benchmark report: leaderboards, the findings in words, and figures, from bench results.

Everything here reads a ``bench.json`` document (:meth:`mecanum.experiments.bench.BenchResult.to_dict`)
and the traced paths; nothing runs a simulation. :func:`write_outputs` writes a whole
bench folder; :func:`regenerate` rebuilds ``report.md`` and the figures of an existing
folder from its ``bench.json`` and ``traces.npz``.

Ranking (docs/decisions.md#bench-ranking): within a scenario, controllers are ranked by
their mean RMS position error over the rollouts they completed; a controller with any
failed rollout ranks after every controller without one.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path

import numpy as np

from mecanum.analysis.bench_numbers import aggregate, fmt as _fmt, leaderboard

__all__ = ["aggregate", "leaderboard", "findings", "adaptive_findings", "summary_text", "summary_markdown", "write_report",
           "write_outputs", "regenerate", "save_traces", "load_traces"]

#: The controllers the findings compare the network with, in order.
COMPARED = ("reference", "pid", "mpc")
NETWORK = "nn"
#: The network that learns from the tracking error (issue 21), compared per scenario with COMPARED.
ADAPTIVE = "nn_adaptive"


def _times(x: float) -> str:
    return f"{x:.0f}x" if x >= 10 else f"{x:.1f}x"


def findings(doc: dict) -> list[str]:
    """The report's answers, in words, computed from the rows: network vs reference, pid and mpc."""
    rows = doc["rows"]
    ctrls = doc["matrix"]["controllers"]
    net = NETWORK
    if net not in ctrls:
        return [f"The paper's network (`{net}`) is not in this bench, so it is not compared with anything."]
    net_rows = {(r["trajectory"], r["profile"], r["scenario"]): r for r in rows if r["controller"] == net}
    net_all = aggregate(list(net_rows.values()))
    if net_all["mean_rms_mm"] is None:
        return [f"Every rollout of the network (`{net}`) failed, so there is nothing to compare."]
    out = []
    for other in COMPARED:
        if other not in ctrls:
            out.append(f"**Accuracy vs `{other}`:** `{other}` is not in this bench (not registered or not "
                       "selected), so the network is not compared with it.")
            continue
        pairs = [(net_rows[k], r) for r in rows if r["controller"] == other
                 for k in [(r["trajectory"], r["profile"], r["scenario"])]
                 if k in net_rows and r["status"] == "ok" and net_rows[k]["status"] == "ok"]
        if not pairs:
            why = next((r["failure"] for r in rows if r["controller"] == other and r["failure"]), None)
            out.append(f"**Accuracy vs `{other}`:** no rollout where both `{net}` and `{other}` completed"
                       + (f" (`{other}` failed: {why})." if why else "."))
            continue
        a = 1e3 * np.array([p[0]["rms_position_error_m"] for p in pairs])
        b = 1e3 * np.array([p[1]["rms_position_error_m"] for p in pairs])
        ratio = float(np.mean(a) / np.mean(b)) if np.mean(b) > 0 else math.inf
        per = a[b > 0] / b[b > 0]
        lower = int(np.sum(a < b))
        word = "lower" if ratio < 0.98 else "higher" if ratio > 1.02 else "about the same"
        by_scn = []
        for scn in doc["matrix"]["scenarios"]:
            sa = [x for x, p in zip(a, pairs) if p[0]["scenario"] == scn]
            sb = [y for y, p in zip(b, pairs) if p[0]["scenario"] == scn]
            if sa and np.mean(sb) > 0:
                by_scn.append(f"{scn} {np.mean(sa) / np.mean(sb):.2f}x")
        out.append(f"**Accuracy vs `{other}`:** over the {len(pairs)} rollouts both completed, the network's mean "
                   f"RMS position error is {np.mean(a):.2f} mm against {np.mean(b):.2f} mm ({ratio:.2f}x, {word}); "
                   f"per rollout its RMS error is a median {np.median(per):.2f}x `{other}`'s, lower in {lower} of "
                   f"{len(pairs)}. By scenario (ratio of means): {', '.join(by_scn)}.")
    variants = [(c, aggregate([r for r in rows if r["controller"] == c])) for c in ctrls if c.startswith(net + "_")]
    variants = [(c, a) for c, a in variants if a["mean_rms_mm"] is not None]
    if variants:
        out.append(f"**Network variants:** mean RMS position error {net_all['mean_rms_mm']:.2f} mm for `{net}`; "
                   + ", ".join(f"{a['mean_rms_mm']:.2f} mm for `{c}`" for c, a in variants) + ".")
    nt = net_all["step_us_median"]
    for other in COMPARED:
        if other not in ctrls:
            continue
        ot = aggregate([r for r in rows if r["controller"] == other])["step_us_median"]
        if ot is None or nt is None or nt <= 0:
            continue
        if other == "mpc":
            out.append(f"**Compute vs `mpc`:** the network takes a median {nt:.1f} us per control step against "
                       f"{ot:.1f} us for the MPC: **{_times(ot / nt)} cheaper per step** (same process, same timer).")
        elif ot >= nt:
            out.append(f"**Compute vs `{other}`:** {nt:.1f} us per step against {ot:.1f} us "
                       f"({_times(ot / nt)} cheaper).")
        else:
            out.append(f"**Compute vs `{other}`:** {nt:.1f} us per step against {ot:.1f} us "
                       f"(the network costs {_times(nt / ot)} as much).")
    out.extend(adaptive_findings(doc))
    if "mpc" not in ctrls:
        out.append("**Compute vs `mpc`:** the MPC is not in this bench, so the network's per-step saving over it is "
                   "not measured here (install the `mpc` extra and include `mpc`).")
    elif not any(r["controller"] == "mpc" and r["status"] == "ok" for r in rows):
        out.append("**Compute vs `mpc`:** no MPC rollout completed, so its per-step cost is not measured "
                   "(see Failures).")
    return out


def adaptive_findings(doc: dict) -> list[str]:
    """`nn_adaptive` against the reference law, the TV-PID and the MPC, per scenario (ratios of mean RMS
    position error over the rollouts both completed); empty when it is not in the bench."""
    rows, ctrls = doc["rows"], doc["matrix"]["controllers"]
    if ADAPTIVE not in ctrls:
        return []
    mine = {(r["trajectory"], r["profile"], r["scenario"]): r for r in rows
            if r["controller"] == ADAPTIVE and r["status"] == "ok"}
    failed = sum(1 for r in rows if r["controller"] == ADAPTIVE and r["status"] != "ok")
    parts = []
    for other in COMPARED:
        if other not in ctrls:
            parts.append(f"`{other}` is not in this bench")
            continue
        by_scn, lower, n = [], 0, 0
        for scn in doc["matrix"]["scenarios"]:
            pairs = [(mine[k]["rms_position_error_m"], r["rms_position_error_m"]) for r in rows
                     if r["controller"] == other and r["scenario"] == scn and r["status"] == "ok"
                     for k in [(r["trajectory"], r["profile"], scn)] if k in mine]
            if pairs:
                a, b = np.array(pairs).T
                n += len(a)
                lower += int(np.sum(a < b))
                by_scn.append(f"{scn} {np.mean(a) / np.mean(b):.2f}x" if np.mean(b) > 0 else f"{scn} -")
        parts.append(f"vs `{other}`: {', '.join(by_scn)} (lower in {lower} of {n} rollouts)" if n
                     else f"vs `{other}`: no rollout both completed")
    head = (f"**Adaptive network (`{ADAPTIVE}`), mean RMS position error by scenario (ratio of means):** "
            + "; ".join(parts) + ".")
    if failed:
        head += f" {failed} of its rollouts failed (see Failures)."
    return [head]


def _matrix_cells(doc, board_ctrls):
    scn = doc["matrix"]["scenarios"]
    rows = doc["rows"]
    cell = {(c, s): aggregate([r for r in rows if r["controller"] == c and r["scenario"] == s])
            for c in board_ctrls for s in scn}
    return scn, cell


def summary_text(doc: dict) -> str:
    """The printed summary: controllers ranked overall; mean RMS (mm) per scenario; median us per step
    (the first sensor's rows), and with a sensing axis its table (:mod:`mecanum.analysis.sensing`)."""
    from mecanum.analysis.sensing import primary, sensing_text

    if doc["matrix"].get("sensors"):
        return _summary_text(primary(doc)) + "\n\n" + sensing_text(doc)
    return _summary_text(doc)


def _summary_text(doc: dict) -> str:
    board = leaderboard(doc["rows"], doc["matrix"]["controllers"])
    ctrls = [c for c, _ in board]
    scn, cell = _matrix_cells(doc, ctrls)
    w = max([len(c) for c in ctrls] + [10])
    cols = [s[:14] for s in scn]
    head = f"{'controller':<{w}} " + " ".join(f"{c:>14}" for c in cols) + f" {'all':>9} {'us/step':>9} {'fail':>5}"
    lines = ["mean RMS position error (mm) per scenario; median compute per control step", head, "-" * len(head)]
    for c, a in board:
        vals = " ".join(f"{_fmt(cell[c, s]['mean_rms_mm'], '.3f'):>14}" for s in scn)
        lines.append(f"{c:<{w}} {vals} {_fmt(a['mean_rms_mm'], '.3f'):>9} {_fmt(a['step_us_median'], '.1f'):>9} "
                     f"{a['failed']:>5d}")
    return "\n".join(lines)


def summary_markdown(doc: dict) -> str:
    """The summary table as Markdown (the one the README shows)."""
    board = leaderboard(doc["rows"], doc["matrix"]["controllers"])
    ctrls = [c for c, _ in board]
    scn, cell = _matrix_cells(doc, ctrls)
    lines = ["| rank | controller | " + " | ".join(scn) + " | all | median us/step | p95 us/step | failed |",
             "|---:|---|" + "---:|" * (len(scn) + 4)]
    for i, (c, a) in enumerate(board, 1):
        vals = " | ".join(_fmt(cell[c, s]["mean_rms_mm"], ".3f") for s in scn)
        lines.append(f"| {i} | `{c}` | {vals} | {_fmt(a['mean_rms_mm'], '.3f')} | {_fmt(a['step_us_median'], '.1f')} "
                     f"| {_fmt(a['step_us_p95'], '.1f')} | {a['failed']} |")
    return "\n".join(lines)


def _board_markdown(board) -> str:
    lines = ["| rank | controller | mean RMS mm | median RMS mm | worst max mm | max abs e_phi deg | mean IAE mm s "
             "| mean effort rad | median us/step | p95 us/step | failed |",
             "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for i, (c, a) in enumerate(board, 1):
        lines.append(f"| {i} | `{c}` | {_fmt(a['mean_rms_mm'], '.3f')} | {_fmt(a['median_rms_mm'], '.3f')} | "
                     f"{_fmt(a['worst_max_mm'], '.2f')} | {_fmt(a['max_ephi_deg'], '.3f')} | "
                     f"{_fmt(a['mean_iae_mm_s'], '.1f')} | {_fmt(a['mean_effort_rad'], '.0f')} | "
                     f"{_fmt(a['step_us_median'], '.1f')} | {_fmt(a['step_us_p95'], '.1f')} | "
                     f"{a['failed']}/{a['rollouts']} |")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------
def save_traces(path, traces: dict) -> None:
    """Write traced paths ``{trajectory: {"desired"|controller: (n, 2)}}`` to an .npz (atomic)."""
    from mecanum.io.files import atomic_write_bytes

    arrays = {f"{t}::{c}": np.asarray(xy, dtype=float) for t, d in traces.items() for c, xy in d.items()}
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def load_traces(path) -> dict:
    """Read :func:`save_traces`' file back (no pickle)."""
    out: dict = {}
    with np.load(path, allow_pickle=False) as z:
        for key in z.files:
            t, _, c = key.partition("::")
            out.setdefault(t, {})[c] = z[key]
    return out


def profile_costs(doc: dict, profile: str = "time_optimal", against: str = "arc_length") -> list[str]:
    """Report lines: what ``profile`` costs in duration against ``against`` and what it saves in error, over the
    rollouts both ran (same controller, trajectory, scenario; both ok). Empty when either profile is missing."""
    rows = [r for r in doc["rows"] if r["status"] == "ok"]
    by = {(r["controller"], r["trajectory"], r["scenario"], r["profile"]): r for r in rows}
    pairs = [(by[k[:3] + (against,)], r) for k, r in by.items() if k[3] == profile and k[:3] + (against,) in by]
    if not pairs:
        return []
    dur = sum(b["steps"] for _, b in pairs) / sum(a["steps"] for a, _ in pairs)
    err = [float(np.mean([p[i][k] for p in pairs])) for k in ("rms_position_error_m", "max_abs_ephi_rad") for i in (0, 1)]
    lines = [f"## Timing profile `{profile}` against `{against}`", "",
             f"Over {len(pairs)} rollout pairs (same controller, path, scenario): `{profile}` takes "
             f"{100 * (dur - 1):+.1f} % duration in total and saves {100 * (1 - err[1] / err[0]):.1f} % of the mean "
             f"RMS position error ({1e3 * err[0]:.3f} -> {1e3 * err[1]:.3f} mm) and {100 * (1 - err[3] / err[2]):.1f} % "
             f"of the mean max heading error ({np.degrees(err[2]):.3f} -> {np.degrees(err[3]):.3f} deg).", "",
             f"| controller | mean RMS position error (mm), {against} | {profile} | max position error (mm), "
             f"{against} | {profile} |", "|---|---:|---:|---:|---:|"]
    for c in doc["matrix"]["controllers"]:
        mine = [(a, b) for a, b in pairs if a["controller"] == c]
        if mine:
            m = [1e3 * float(np.mean([p[i][key] for p in mine])) for key in ("rms_position_error_m",
                 "max_position_error_m") for i in (0, 1)]
            lines.append(f"| `{c}` | {m[0]:.3f} | {m[1]:.3f} | {m[2]:.3f} | {m[3]:.3f} |")
    return lines + [""]


def _header(doc: dict, failed: list, command: str) -> list[str]:
    """The report's first lines: machine, matrix, command and how the compute time was measured."""
    meta = doc["meta"]
    lines = ["# mecanum bench report", "",
             f"Ran on **{meta.get('cpu', '?')}**, Python {meta.get('python', '?')}, numpy {meta.get('numpy', '?')}, "
             f"mecanum {meta.get('mecanum', '?')}, plant `{meta.get('plant', '?')}`, seed {meta.get('seed', '?')}; "
             f"started {meta.get('started_utc', '?')}, {meta.get('elapsed_s', 0):.0f} s.", "",
             f"{len(doc['rows'])} rollouts: {len(doc['matrix']['controllers'])} controllers x "
             f"{len(doc['matrix']['trajectories'])} trajectories x {len(doc['matrix']['profiles'])} profiles x "
             f"{len(doc['matrix']['scenarios'])} scenarios; {len(failed)} failed.", ""]
    if command:
        lines += [f"Command: `{command}`", ""]
    where = ("in this one process" if meta.get("workers", 1) == 1 else
             f"in {meta['workers']} worker processes running side by side (one per core, each taking whole "
             "trajectory x profile blocks)")
    return lines + [f"Compute time: each controller's `command` call timed with `time.perf_counter_ns` {where}, "
                    f"after {meta.get('warmup_steps', '?')} untimed warm-up steps per controller, rollouts "
                    "interleaved across controllers, garbage collector paused during rollouts. Numbers below are "
                    "medians over rollouts of each rollout's median (or 95th percentile) step time.", ""]


def _report_figures(out: Path, doc: dict, traces: dict) -> tuple:
    """(figures, controllers) of a bench report (``doc``: its primary rows, :func:`mecanum.analysis.sensing.primary`),
    the costliest first; the figures as (file, kind, inputs) for :func:`mecanum.analysis.report_figures.report_jobs`,
    which makes and draws them in the drawing process: nothing here computes their numbers or imports matplotlib."""
    figdir = out / "figures"
    rows = doc["rows"]
    figures = [(figdir / "error_vs_compute.png", "scatter", ({"rows": rows, "matrix": doc["matrix"]},))]
    figures += [(figdir / f"paths_{name}.png", "paths", (name, tr, doc.get("trace_scenario"), doc.get("trace_profile")))
                for name, tr in traces.items() if "desired" in tr]
    figures += [(figdir / f"bar_{s}.png", "bar", (rows, s)) for s in doc["matrix"]["scenarios"]]
    return figures, doc["matrix"]["controllers"]


def _report_text(doc: dict, traces: dict, command: str, sensing: list) -> str:
    """report.md of a bench (``doc``: its primary rows; ``sensing``: the ``## Sensing`` section, or [])."""
    ctrls = doc["matrix"]["controllers"]
    rows = doc["rows"]
    failed = [r for r in rows if r["status"] != "ok"]
    lines = _header(doc, failed, command)
    lines += ["## Findings", "", *[f"- {s}" for s in findings(doc)], "",
              "## Summary", "", "Mean RMS position error (mm) per scenario, ranked over all scenarios.", "",
              summary_markdown(doc), "", *profile_costs(doc), "## Leaderboard per scenario", ""]
    for s in doc["matrix"]["scenarios"]:
        board = leaderboard(rows, ctrls, s)
        params = doc.get("scenario_parameters", {}).get(s, {})
        ptxt = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}" for k, v in params.items())
        lines += [f"### {s}", "", f"Parameters: {ptxt or 'none (the paper setting)'}.", "", _board_markdown(board), ""]
        lines += [f"![{s}](figures/bar_{s}.png)", ""]
    if traces:
        lines += ["## Paths", "", f"Each named trajectory under scenario `{doc.get('trace_scenario')}`, profile "
                  f"`{doc.get('trace_profile')}`: desired (dashed) and every controller's actual path.", ""]
        lines += [line for name, tr in traces.items() if "desired" in tr
                  for line in (f"![{name}](figures/paths_{name}.png)", "")]
    lines += ["## Error against compute", "", "The paper's claim in one picture: lower-left is better.", "",
              "![error vs compute](figures/error_vs_compute.png)", "", "## Failures", ""]
    if failed:
        lines += ["| controller | trajectory | profile | scenario | failure |", "|---|---|---|---|---|"]
        lines += [f"| `{r['controller']}` | {r['trajectory']} | {r['profile']} | {r['scenario']} | "
                  f"{str(r['failure']).replace('|', '/')} |" for r in failed[:100]]
        if len(failed) > 100:
            lines.append(f"\n... and {len(failed) - 100} more (see bench.json).")
    else:
        lines.append("None.")
    lines += ["", *sensing, "## Definitions", "",
              "- position error: |(x_d - x, y_d - y)| at each control step (m); RMS and max over the run.",
              "- max abs e_phi: largest heading error (wrapped). IAE: integral of the position error over time.",
              "- effort: integral of sum |w_i| over time (rad). Failed rollouts are excluded from the means and "
              "counted in `failed`; a controller with failures ranks after those without.", ""]
    return "\n".join(lines)


@contextlib.contextmanager
def _figures_drawn(figures: tuple, drawing):
    """Draw ``figures`` ((figures, controllers) of :func:`_report_figures`) while the block runs, in ``drawing``
    (a DrawingProcess, which has imported matplotlib meanwhile) when given; on leaving, wait for them
    (without ``drawing``: draw them here, on every core)."""
    from mecanum.analysis import report_figures as rf

    if drawing is not None:
        drawing.start(rf.report_jobs, *figures)
    yield
    if drawing is not None:
        drawing.finish()
    else:
        from mecanum.analysis.drawing import PRELOAD, draw_all

        draw_all(rf.report_jobs(*figures), preload=PRELOAD)


def write_report(out, doc: dict, traces: dict, command: str = "", drawing=None) -> list[Path]:
    """Write ``report.md`` and ``figures/*.png`` into folder ``out``; return the files written.

    ``drawing``: a :class:`~mecanum.analysis.drawing.DrawingProcess` forked earlier, which draws the
    figures (it has imported matplotlib while the bench ran); without one they are drawn here.

    With a sensing axis the leaderboards use the first sensor's rows and a ``## Sensing`` section
    tables every sensor (:mod:`mecanum.analysis.sensing`)."""
    from mecanum.analysis.sensing import primary, sensing_markdown
    from mecanum.io.files import atomic_writer

    out = Path(out)
    main = primary(doc)
    figures = _report_figures(out, main, traces)
    (out / "figures").mkdir(exist_ok=True)
    with _figures_drawn(figures, drawing):
        with atomic_writer(out / "report.md") as fh:
            fh.write(_report_text(main, traces, command, sensing_markdown(doc)))
    kinds = ("bar", "paths", "scatter")  # the report's order
    return [f for f, _, _ in sorted(figures[0], key=lambda f: kinds.index(f[1]))] + [out / "report.md"]


def write_outputs(out, result, cfg, command: str = "", drawing=None) -> list[str]:
    """Write a bench folder: bench.json, traces.npz, report.md, figures/, config.toml; return the names.
    ``drawing``: as for :func:`write_report`; the figures are handed to it first, and the other files
    are written while it draws.

    Everything is staged and published at the end (io.staged_output): a bench that fails
    while writing leaves nothing new in ``out``.
    """
    from mecanum.analysis.sensing import primary, sensing_markdown
    from mecanum.sim.build import write_config
    from mecanum.io import jsonout
    from mecanum.io.files import atomic_writer, staged_output

    out = Path(out)
    doc = result.to_dict()
    with staged_output(out) as stage:
        main = primary(doc)
        (stage / "figures").mkdir()
        with _figures_drawn(_report_figures(stage, main, result.traces), drawing):
            with atomic_writer(stage / "bench.json") as fh:
                jsonout.dump(doc, fh, indent=1)  # strict JSON: a non-finite figure is null
                fh.write("\n")
            save_traces(stage / "traces.npz", result.traces)
            with atomic_writer(stage / "report.md") as fh:
                fh.write(_report_text(main, result.traces, command, sensing_markdown(doc)))
            write_config(cfg, stage / "config.toml", note=f"Bench matrix resolved into [bench].\n{command}")
        names = sorted(f.name for f in stage.iterdir())
    return names


def regenerate(out) -> list[Path]:
    """Rebuild report.md and figures of a bench folder from its bench.json and traces.npz."""
    from mecanum.errors import ConfigError
    out = Path(out)
    import zipfile

    from mecanum.io.files import MAX_TABLE_BYTES, read_input, read_input_text

    try:
        doc = json.loads(read_input_text(out / "bench.json", "--report"))
        traces = {}
        if (out / "traces.npz").exists():
            traces = load_traces(io.BytesIO(read_input(out / "traces.npz", "--report", MAX_TABLE_BYTES)))
    except (ValueError, OSError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise ConfigError(f"--report: cannot read the bench in {out} ({exc.__class__.__name__})") from None
    return write_report(out, doc, traces, command=doc.get("meta", {}).get("command", ""))
