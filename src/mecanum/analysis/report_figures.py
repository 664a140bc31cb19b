"""The bench report's figures: a bar chart per scenario, the traced paths, error against compute.

Each function draws one matplotlib Figure on its own Agg canvas (:mod:`mecanum.analysis.canvas`,
no pyplot) and writes it atomically; :func:`mecanum.analysis.report.write_report` hands them to
:mod:`mecanum.analysis.drawing` as jobs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mecanum.analysis.bench_numbers import aggregate, fmt, leaderboard
from mecanum.analysis.canvas import new_figure, save_figure

__all__ = ["colors", "report_jobs", "bar_figure", "paths_figure", "scatter_figure"]


def colors(controllers) -> dict:
    import matplotlib

    cmap = matplotlib.colormaps["tab10"]
    return {c: cmap(i % 10) for i, c in enumerate(controllers)}


def report_jobs(figures, controllers) -> list:
    """The drawing jobs (file, zero-argument function) of a bench report's ``figures``, (file, kind, inputs)
    with kind ``bar`` (rows, scenario: that scenario's leaderboard), ``paths`` (name, trace, scenario,
    profile) or ``scatter`` (doc), in their order, each controller in its colour. Made in the drawing
    process (which has matplotlib), as are the leaderboards the bars show."""
    from functools import partial

    palette = colors(controllers)
    jobs = []
    for f, kind, inputs in figures:
        if kind == "paths":
            name, trace, scenario, profile = inputs
            jobs.append((f, partial(paths_figure, name, trace, palette, scenario, profile, f)))
        elif kind == "bar":
            rows, scenario = inputs
            jobs.append((f, partial(_bar_of, rows, controllers, scenario, palette, f)))
        else:
            jobs.append((f, partial(scatter_figure, *inputs, palette, f)))
    return jobs


def _bar_of(rows, controllers, scenario, colors, path: Path) -> None:
    bar_figure(leaderboard(rows, controllers, scenario), scenario, colors, path)


def bar_figure(board, scenario, colors, path: Path) -> None:
    done = [(c, a) for c, a in board if a["mean_rms_mm"] is not None]
    fig, ax = new_figure(figsize=(6.4, 0.45 * max(3, len(done)) + 1.0))
    names = [c for c, _ in done][::-1]
    vals = [max(a["mean_rms_mm"], 1e-6) for _, a in done][::-1]
    ax.barh(names, vals, color=[colors[c] for c in names])
    ax.set_xscale("log")
    for y, (c, v) in enumerate(zip(names, vals)):
        us = dict(done)[c]["step_us_median"]
        ax.text(v, y, f"  {v:.3g} mm, {fmt(us, '.1f')} us", va="center", fontsize=8)
    ax.set_xlabel("mean RMS position error (mm, log scale)")
    ax.set_title(f"scenario: {scenario}")
    ax.set_xlim(right=max(vals) * 30 if vals else 1)
    save_figure(fig, path, bbox_inches="tight")


def paths_figure(name, trace, colors, scenario, profile, path: Path) -> None:
    """Left: the whole path (axes fitted to the desired path, so a runaway is cut off); right: the start."""
    fig, axes = new_figure(1, 2, figsize=(11.0, 5.0), gridspec_kw={"width_ratios": [1.5, 1]})
    d = trace["desired"]
    k0 = min(len(d) - 1, 30)  # the first 3 s at dt = 0.1 s
    starts = np.array([xy[0] for c, xy in trace.items() if c != "desired"] + [d[0]])
    zoom = np.vstack([d[: k0 + 1], starts])
    for ax, box in ((axes[0], d), (axes[1], zoom)):
        ax.plot(d[:, 0], d[:, 1], "k--", lw=1.6, label="desired", zorder=5)
        for c, xy in trace.items():
            if c != "desired":
                ax.plot(xy[:, 0], xy[:, 1], lw=1.0, color=colors.get(c), label=c)
        ax.plot(d[0, 0], d[0, 1], "ko", ms=4)
        lo, hi = box.min(axis=0), box.max(axis=0)
        pad = 0.08 * max(hi - lo) + 0.05
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    axes[0].set_title(f"{name}: scenario {scenario}, profile {profile}")
    axes[1].set_title("the start (first 3 s of the path)")
    axes[0].legend(fontsize=7, loc="best")
    save_figure(fig, path, bbox_inches="tight")


def scatter_figure(doc, colors, path: Path) -> None:
    rows = doc["rows"]
    markers = "osD^v<>p*h"
    fig, ax = new_figure(figsize=(7.6, 4.8))
    big = []
    for c in doc["matrix"]["controllers"]:
        a = aggregate([r for r in rows if r["controller"] == c])
        if a["mean_rms_mm"] is None or a["step_us_median"] is None:
            continue
        for j, s in enumerate(doc["matrix"]["scenarios"]):
            b = aggregate([r for r in rows if r["controller"] == c and r["scenario"] == s])
            if b["mean_rms_mm"] is not None and b["step_us_median"] is not None:
                ax.scatter(b["step_us_median"], max(b["mean_rms_mm"], 1e-6), color=colors[c], alpha=0.35, s=14,
                           marker=markers[j % len(markers)])
        big.append(ax.scatter(a["step_us_median"], max(a["mean_rms_mm"], 1e-6), color=colors[c], s=70,
                              edgecolor="k", zorder=5, label=c))
    first = ax.legend(handles=big, fontsize=7, title="controller (all scenarios)", title_fontsize=7,
                      loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.add_artist(first)
    small = [ax.scatter([], [], color="0.5", alpha=0.6, s=14, marker=markers[j % len(markers)], label=s)
             for j, s in enumerate(doc["matrix"]["scenarios"])]
    ax.legend(handles=small, fontsize=7, title="scenario (small marks)", title_fontsize=7, loc="lower left",
              bbox_to_anchor=(1.01, 0.0))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("median compute per control step (us, log)")
    ax.set_ylabel("mean RMS position error (mm, log)")
    ax.set_title("tracking error against compute per step")
    ax.grid(True, which="both", alpha=0.3)
    save_figure(fig, path, bbox_inches="tight")
