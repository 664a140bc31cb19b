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
    """Each frame shows its time in the axes' top left corner (dark text on the white axes), and the
    stamp changes with the time: frames 0 and 11 of the circle (robot far away) differ there."""
    traj = mecanum.make_trajectory(get("circle"), "paper")
    res = mecanum.simulate(traj, mecanum.ReferenceController())
    save_animation(res, traj, tmp_path / "a.gif", frames=12)
    im = Image.open(tmp_path / "a.gif")
    corners = []
    for i in (0, 11):
        im.seek(i)
        rgb = np.asarray(im.convert("RGB"), dtype=int)
        h, w, _ = rgb.shape
        corners.append(rgb[int(0.08 * h):int(0.16 * h), int(0.14 * w):int(0.40 * w)].sum(axis=2))
    for c in corners:
        assert (c < 200).sum() > 20  # text pixels
    assert (corners[0] != corners[1]).sum() > 10  # "t = 0.0 s" against the last time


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
