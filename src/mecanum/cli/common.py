"""Helpers shared by the sub-commands: common options, config loading, output folders."""

from __future__ import annotations

from pathlib import Path

__all__ = ["add_config_option", "add_out_option", "add_mcap_options", "write_mcap_option", "load", "out_dir", "warn",
           "check_workers"]


def add_config_option(p) -> None:
    p.add_argument("--config", metavar="F", help="TOML configuration file (any subset of fields; "
                                                 "the rest take the paper's defaults)")


def add_out_option(p, default: str) -> None:
    p.add_argument("--out", metavar="DIR", default=default, help=f"output folder (default: {default})")
    p.add_argument("--overwrite", action="store_true", help="allow writing into a non-empty output folder")


def warn(message: str | None) -> None:
    """Print a one-line warning to stderr (nothing for None)."""
    import sys

    if message:
        print(f"mecanum: warning: {message}", file=sys.stderr)


def check_workers(workers) -> None:
    """Refuse ``--workers`` below 1 (None: the command chooses) before anything is read or written."""
    if workers is not None and workers < 1:
        from mecanum.errors import ConfigError

        raise ConfigError(f"--workers: must be at least 1 (got {workers})")


def load(args):
    """The validated configuration named by ``--config`` (defaults without it)."""
    from mecanum.sim.build import load_config

    return load_config(args.config)


def out_dir(args) -> Path:
    """Create ``--out``; refuse a non-empty folder unless ``--overwrite``."""
    from mecanum.io.files import prepare_output_dir

    return prepare_output_dir(args.out, overwrite=args.overwrite)


def add_mcap_options(p) -> None:
    p.add_argument("--mcap", metavar="FILE", help="also write the run as an MCAP log FILE.mcap (formats extra): "
                                                  "opens in Foxglove and Rerun; see --mcap-profile")
    p.add_argument("--mcap-profile", choices=("foxglove", "ros2"), default="foxglove",
                   help="foxglove: Foxglove's schemas (protobuf) and JSON signals; ros2: ROS 2 messages "
                        "(/odom, /cmd_vel, /plan, /tf, ...) for ros2 bag play and rosbags (default foxglove)")


def write_mcap_option(args, result, traj, robot) -> None:
    """Write ``--mcap`` (if given) for ``result``; print its name."""
    if getattr(args, "mcap", None) is None:
        return
    from mecanum.formats.mcap_log import write_mcap

    write_mcap(args.mcap, result, traj, robot, args.mcap_profile)
    print(f"wrote {args.mcap} ({args.mcap_profile} profile)")
