import subprocess
import sys

import numpy as np
import pytest

from mecanum.cli import main


def mecanum(*args):
    """Run the CLI in a subprocess (as a user would); returns CompletedProcess."""
    return subprocess.run([sys.executable, "-m", "mecanum.cli", *args], capture_output=True, text=True, timeout=300)


def test_help_and_version():
    r = mecanum("--help")
    assert r.returncode == 0 and "run" in r.stdout and "trajectory" in r.stdout
    r = mecanum("--version")
    assert r.returncode == 0 and r.stdout.startswith("mecanum ")


@pytest.mark.parametrize("toml,expect", [
    ("[trajectory]\nmax_speed = -1.0\n", "trajectory.max_speed: must be in (0, 10] m/s (got -1.0)"),
    ("[trajectory]\ndt = 0\n", "trajectory.dt: must be in (0, 10] s (got 0.0)"),
    ("[trajectory]\ncontrol_points = [[0, 0]]\n", "trajectory.control_points: needs at least 2 points"),
    ("[trajectory]\ncontrol_points = [[1, 1], [1, 1], [1, 1]]\n", "the path has zero length"),
    ("[trajectory]\ncontrol_points = [[0, 0], [nan, 1]]\n", "trajectory.control_points[1]: must be finite"),
    ("[trajectory]\nspeed = 1\n", "trajectory.speed: unknown key"),
    ("[robot]\nwheel_radius = \"big\"\n", "robot.wheel_radius: must be a number"),
    ("[network]\nlearning_rate = inf\n", "network.learning_rate: must be in [0, 10] (got inf)"),
])
def test_bad_config_exit_2_one_line(tmp_path, toml, expect):
    f = tmp_path / "bad.toml"
    f.write_text(toml)
    for cmd in ("trajectory", "run"):
        r = mecanum(cmd, "--config", str(f), "--out", str(tmp_path / "o"))
        assert r.returncode == 2, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and expect in lines[0] and "Traceback" not in r.stderr
        assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_bad_controller_option(tmp_path):
    r = mecanum("run", "--controller", "bogus", "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--controller: must be one of" in r.stderr


def test_trajectory_command(tmp_path):
    assert main(["trajectory", "--out", str(tmp_path)]) == 0
    for f in ("trajectory.csv", "path.png", "velocities.png", "config.toml"):
        assert (tmp_path / f).stat().st_size > 0
    data = np.genfromtxt(tmp_path / "trajectory.csv", delimiter=",", names=True)
    assert abs(len(data) - 1073) <= 0.05 * 1073 and np.all(data["v_d"] <= 0.3 + 1e-12)


def test_refuses_non_empty_out(tmp_path):
    (tmp_path / "keep.txt").write_text("mine")
    r = mecanum("trajectory", "--out", str(tmp_path))
    assert r.returncode == 2 and "--overwrite" in r.stderr
    assert (tmp_path / "keep.txt").read_text() == "mine"


def test_divergence_is_a_clear_error(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[network]\nlearning_rate = 10.0\ninit = \"random\"\ninit_scale = 5.0\nweight_bound = 50.0\n"
                 "[simulation]\ninitial_pose = [1.0, -1.0, 1.0]\n")
    r = mecanum("run", "--config", str(f), "--out", str(tmp_path / "o"), "--no-figures", "--no-compare")
    assert r.returncode == 2 and "network diverged at step" in r.stderr and r.stderr.count("\n") == 1
    assert not any((tmp_path / "o").iterdir())  # nothing half written


def test_video_option_checked_before_running(tmp_path):
    r = mecanum("run", "--out", str(tmp_path / "o"), "--video", str(tmp_path / "v.avi"))
    assert r.returncode == 2 and "--video: must end in .mp4 or .gif" in r.stderr
    assert not (tmp_path / "o").exists()


def test_mpc_solver_falling_short_is_warned(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[controller]\ntype = "mpc"\n[mpc]\nmax_iter = 1\n[trajectory]\npath = "circle"\n')
    r = mecanum("run", "--config", str(f), "--out", str(tmp_path / "o"), "--no-figures", "--no-compare")
    assert r.returncode == 0 and "mecanum: warning: the MPC's QP stopped short" in r.stderr
