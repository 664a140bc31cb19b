"""The ``mecanum`` command line: argument parsing and printing only.

Each sub-command lives in its own module of this package, exposing ``add_parser(sub)`` and
``run(args) -> int``; :data:`COMMANDS` lists them. Every command calls the library.

Exit status: 0 success; 2 bad input (one line on stderr, no traceback: ConfigError,
DivergenceError from a gain that makes the network diverge, ...); 1 an internal error.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import importlib
import os
import sys
import warnings

__all__ = ["main", "COMMANDS"]

#: Sub-command modules, in the order ``--help`` shows them.
COMMANDS = ["trajectory", "run", "evaluate", "train", "bench", "export_c", "verify_c", "sweep", "export_ros2",
            "reproduce", "app"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, like every other bad input
        self.exit(2, f"mecanum: error: {message}\n")


class _Version(argparse.Action):
    """``--version``: the version is looked up only when asked for (mecanum.version is lazy)."""

    def __call__(self, parser, namespace, values, option_string=None):
        from mecanum.version import __version__

        print(f"mecanum {__version__}")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser with every available sub-command."""
    p = _Parser(prog="mecanum", description="Trajectory tracking control of four-mecanum-wheel mobile robots "
                                            "(Ly et al. 2023 and beyond).")
    p.add_argument("--version", action=_Version, nargs=0, help="show program's version number and exit")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        try:
            mod = importlib.import_module(f".{name}", __package__)
        except ModuleNotFoundError as exc:
            if exc.name == f"{__package__}.{name}":
                continue  # a command not built yet
            raise
        mod.add_parser(sub)
    return p


def main(argv=None) -> int:
    """Entry point of the console script; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    drawing = None
    if argv[:1] in (["run"], ["bench"]):  # the figure process forks first: it imports matplotlib meanwhile
        prefork = importlib.import_module(f".{argv[0]}", __package__).prefork
        with warnings.catch_warnings():  # the figure process keeps the filter it forks with (below)
            warnings.filterwarnings("error", _FP_WARNINGS, RuntimeWarning)
            drawing = prefork(argv)
    with drawing if drawing is not None else contextlib.nullcontext():  # unused: stopped on the way out
        return _main(argv, drawing)


def _main(argv, drawing) -> int:
    from mecanum.errors import ConfigError
    from mecanum.errors import DivergenceError
    from mecanum.errors import PlantError
    from mecanum.errors import PoseError

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    args.drawing = drawing
    restore = _terminate_as_interrupt()
    try:
        with warnings.catch_warnings():  # numpy's floating-point warnings never reach stderr: they are errors
            warnings.filterwarnings("error", _FP_WARNINGS, RuntimeWarning)
            return int(args.func(args) or 0)
    except (ConfigError, DivergenceError, PoseError, PlantError) as exc:
        print(f"mecanum: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print(f"mecanum: interrupted{_notes(exc)}", file=sys.stderr)
        return 130
    except OSError as exc:
        if exc.errno in _ENVIRONMENT_ERRNOS:  # the environment's fault: one line, no "internal error"
            where = f" ({exc.filename})" if exc.filename else ""
            print(f"mecanum: error: {exc.strerror or exc.__class__.__name__}{where}{_notes(exc)}", file=sys.stderr)
            return 2
        if os.environ.get("MECANUM_DEBUG"):
            raise
        return _report_internal(exc)
    except Exception as exc:  # an internal error: one line, the traceback only on request
        if os.environ.get("MECANUM_DEBUG"):
            raise
        return _report_internal(exc)
    finally:
        restore()


def _terminate_as_interrupt():
    """Treat SIGTERM like Ctrl-C while a command runs (its temporary folders are removed, a sweep says
    how to resume); returns the function that puts the previous handler back."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def interrupt(signum, frame):
        raise KeyboardInterrupt("terminated")

    previous = signal.signal(signal.SIGTERM, interrupt)
    return lambda: signal.signal(signal.SIGTERM, previous)


#: numpy's floating-point RuntimeWarnings (an overflow, an invalid or a division by zero): raised
#: as errors inside a command, so none is ever printed with its source line (decisions#strict-json).
_FP_WARNINGS = r"(overflow|invalid value|divide by zero|underflow) encountered"

#: OSError numbers that are the environment's, not mecanum's: a full disk or quota, a read-only or
#: too small file system (docs/decisions.md#environment-errors).
_ENVIRONMENT_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EFBIG, errno.ECHILD}


def _report_internal(exc) -> int:
    print(f"mecanum: internal error: {exc.__class__.__name__}: {_one_line(exc)} "
          "(set MECANUM_DEBUG=1 for the traceback)", file=sys.stderr)
    return 1


def _notes(exc) -> str:
    notes = getattr(exc, "__notes__", None)
    return f" ({'; '.join(notes)})" if notes else ""


def _one_line(exc) -> str:
    return " ".join(str(exc).split()) + _notes(exc)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
