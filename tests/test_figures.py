"""Figures read results; these check what they show, not only that a file appeared."""

import numpy as np
from PIL import Image

import mecanum
from mecanum.analysis.figures import save_animation, save_path_figure, turning_reversals
from mecanum.paths import get


def test_default_path_has_nine_marked_reversals():
    traj = mecanum.make_trajectory(get("default"), "paper")
    rev = turning_reversals(traj)
    assert len(rev) == 9
    k = get("default").curvature(traj.u)
    assert all(np.sign(k[i]) != np.sign(k[i - 1]) for i in rev)


def test_circle_has_no_reversal_and_s_curve_one():
    assert len(turning_reversals(mecanum.make_trajectory(get("circle"), "paper"))) == 0
    assert len(turning_reversals(mecanum.make_trajectory(get("s_curve"), "paper"))) == 1


def test_animation_frames_follow_the_robot(tmp_path):
    traj = mecanum.make_trajectory(get("circle"), "paper")
    res = mecanum.simulate(traj, mecanum.ReferenceController())
    save_animation(res, traj, tmp_path / "a.gif", frames=12)
    im = Image.open(tmp_path / "a.gif")
    assert im.n_frames == 12
    frames = []
    for i in (0, 11):
        im.seek(i)
        frames.append(np.asarray(im.convert("RGB"), dtype=int))
    assert np.abs(frames[0] - frames[1]).sum() > 0  # the robot moved between first and last frame


def test_animation_frames_carry_their_time_stamp(tmp_path):
    """Every frame shows its time just inside the axes' top left corner (dark text on the white axes; the
    corner found from the frame's spines), and the stamp changes with the time."""
    traj = mecanum.make_trajectory(get("circle"), "paper")
    res = mecanum.simulate(traj, mecanum.ReferenceController())
    save_animation(res, traj, tmp_path / "a.gif", frames=12)
    im = Image.open(tmp_path / "a.gif")
    corners = []
    for i in range(im.n_frames):
        im.seek(i)
        grey = np.asarray(im.convert("RGB"), dtype=int).sum(axis=2)
        dark = grey < 150
        h, w = dark.shape
        top = np.flatnonzero(dark.sum(axis=1) > 0.3 * w).min()  # the top spine
        left = np.flatnonzero(dark.sum(axis=0) > 0.3 * h).min()  # the left spine
        corner = grey[top + 2:top + 16, left + 3:left + 75] < 450  # text pixels (the grid is lighter)
        assert corner.sum() > 10, f"frame {i}: no time stamp"  # (none without a stamp)
        corners.append(corner)
    assert (corners[0] != corners[-1]).sum() > 10  # "t = 0.0 s" against the last time


def test_path_figure_written_as_png(tmp_path):
    traj = mecanum.make_trajectory(get("default"), "paper")
    save_path_figure(traj, tmp_path / "p.png")
    im = Image.open(tmp_path / "p.png")
    assert im.format == "PNG" and min(im.size) > 300


def test_drawing_figures_leaves_the_users_matplotlib_state_alone(tmp_path):
    """No backend switch and no pyplot: a user's interactive session keeps its backend and figures."""
    import subprocess
    import sys

    code = f"""
import sys
import matplotlib
matplotlib.use("svg")  # the user's choice, which the library must keep
import mecanum
from mecanum.analysis.figures import save_animation, save_run_figures
from mecanum.analysis.report_figures import bar_figure
from mecanum.paths import get
from mecanum.sweep.figures import save_error_distributions
traj = mecanum.make_trajectory(get("circle"), "paper")
res = mecanum.simulate(traj, mecanum.NeuralController())
out = {str(tmp_path)!r}
save_run_figures(res, traj, out)
save_animation(res, traj, out + "/a.gif", frames=3)
bar_figure([("nn", {{"mean_rms_mm": 1.0, "step_us_median": 2.0}})], "nominal", {{"nn": "k"}}, out + "/bar.png")
save_error_distributions([{{k: 0.001 * i for k in ("max_abs_ex_m", "max_abs_ey_m", "max_abs_ephi_rad",
                                                  "rms_position_error_m")}} for i in range(10)], out + "/err.png")
assert "matplotlib.pyplot" not in sys.modules, "pyplot was imported"
assert matplotlib.get_backend() == "svg", matplotlib.get_backend()
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "fig12_wheel_speed_errors.png").stat().st_size > 0


def test_no_backend_switch_in_the_package():
    from pathlib import Path

    src = Path(mecanum.__file__).parent
    offenders = [str(p.relative_to(src)) for p in src.rglob("*.py")
                 if "matplotlib.use(" in p.read_text() or "import matplotlib.pyplot" in p.read_text()]
    assert offenders == []


def _busy_figure(new_figure):
    """A figure with what the tight box must cover: log axes (mathtext tick labels), an equal-aspect axes,
    a title, a legend outside the axes, text beyond the data."""
    fig, (a, b) = new_figure(1, 2, figsize=(7, 3))
    a.barh(["one", "two"], [0.02, 300.0])
    a.set_xscale("log")
    a.text(300.0, 1, "  300 mm, 4.5 us", va="center", fontsize=8)
    a.set_title("scenario: offset")
    b.plot([0, 1, 2], [0, 1, 0], label="a path")
    b.set_aspect("equal", adjustable="box")
    b.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def test_save_figure_tight_is_savefigs_tight_byte_for_byte(tmp_path):
    """save_figure's tight box (get_tightbbox, no layout-only draw) gives savefig's own bbox_inches='tight' file."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from mecanum.analysis.canvas import new_figure, save_figure

    def plain(nrows, ncols, figsize):  # matplotlib's own canvas
        fig = Figure(figsize=figsize)
        FigureCanvasAgg(fig)
        return fig, fig.subplots(nrows, ncols)

    save_figure(_busy_figure(new_figure), tmp_path / "ours.png", bbox_inches="tight")
    _busy_figure(plain).savefig(tmp_path / "theirs.png", dpi=110, bbox_inches="tight")
    assert (tmp_path / "ours.png").read_bytes() == (tmp_path / "theirs.png").read_bytes()


def test_shared_text_sizes_and_math_parses_are_a_fresh_renderers():
    """Text sizes through the canvas' renderers (the shared store, the shared mathtext parser) equal a fresh
    RendererAgg's, asked twice, and a FontProperties changed after its size was stored gets its new size."""
    from matplotlib.backends.backend_agg import RendererAgg
    from matplotlib.font_manager import FontProperties

    from mecanum.analysis.canvas import new_figure

    fig, _ = new_figure(figsize=(2, 2), dpi=110)
    shared = fig.canvas.get_renderer()
    prop = FontProperties(size=10)
    for text, math in (("nominal", False), ("$\\mathdefault{10^{2}}$", True), ("  0.0123 mm, 3.4 us", False)):
        own = RendererAgg(50, 50, 110).get_text_width_height_descent(text, prop, math)
        assert shared.get_text_width_height_descent(text, prop, math) == own
        assert shared.get_text_width_height_descent(text, prop, math) == own  # from the store
    prop.set_size(14)
    assert (shared.get_text_width_height_descent("nominal", prop, False)
            == RendererAgg(50, 50, 110).get_text_width_height_descent("nominal", prop, False))
