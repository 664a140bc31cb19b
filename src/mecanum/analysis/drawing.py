"""Drawing a list of figures on several cores while the caller goes on with other work.

`mecanum run` and `mecanum bench` spend most of their time in matplotlib. :class:`Drawing`
takes (file name, zero-argument drawing function) jobs, forks helper processes that start
on them at once, and lets the calling process join in when it reaches :meth:`Drawing.finish`:
every process takes the next undrawn job from a shared counter until none is left, so the
work spreads itself over the cores whatever each job costs. Forked helpers inherit the
data (no pickling) and the monkeypatches of a test. Each job writes its own file (atomically),
so the files are those of a one-process run byte for byte. Where fork is not available (not
Linux) or there is one core, everything is drawn in the calling process.
docs/decisions.md#parallel-figures.

:class:`DrawingProcess` is forked before the data exists: it imports matplotlib while the caller
simulates, then takes its jobs (pickled) and draws them with a :class:`Drawing` of its own, so
matplotlib is imported once, off the caller's path (docs/decisions.md#drawing-process).
"""

from __future__ import annotations

import os
import sys

__all__ = ["Drawing", "DrawingProcess", "draw_all", "cores", "die_with_parent", "PRELOAD"]

#: What a :class:`DrawingProcess` imports while it waits for its jobs (what the figures use).
PRELOAD = ("matplotlib.figure", "matplotlib.backends.backend_agg", "matplotlib.patches", "PIL.Image")


def cores() -> int:
    """CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def die_with_parent(parent: int) -> None:
    """In a forked process: be killed when the parent dies (Linux prctl PR_SET_PDEATHSIG), so a
    killed `mecanum run` leaves no process drawing into its abandoned staging folder."""
    try:
        import ctypes
        import signal

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        return
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


class Drawing:
    """Start drawing ``jobs`` (name, function) in ``helpers`` forked processes (default: cores - 1).

    Put the costliest jobs first. :meth:`finish` draws what is left in this process, waits
    for the helpers and re-raises the first failure of any of them.
    """

    def __init__(self, jobs, helpers: int | None = None, preload=()):
        self.jobs = list(jobs)
        n = cores() - 1 if helpers is None else helpers
        n = min(n, len(self.jobs) - 1)
        _import(preload if n > 0 else ())  # once, here: the helpers inherit it
        self.procs = []
        self._errors = None
        self._next = None
        self._i = 0
        self._parent = os.getpid()
        if n > 0 and sys.platform.startswith("linux"):
            import multiprocessing

            ctx = multiprocessing.get_context("fork")
            self._next = ctx.Value("i", 0)
            self._errors = ctx.SimpleQueue()
            self.procs = [ctx.Process(target=self._helper, daemon=True) for _ in range(n)]
            for p in self.procs:
                p.start()

    def _take(self) -> int:
        if self._next is None:
            self._i += 1
            return self._i - 1
        with self._next.get_lock():
            i = self._next.value
            self._next.value = i + 1
        return i

    def _drain(self) -> None:
        while (i := self._take()) < len(self.jobs):
            self.jobs[i][1]()

    def _helper(self) -> None:
        die_with_parent(self._parent)
        try:
            self._drain()
        except BaseException as exc:  # handed to the parent, which raises it
            try:
                self._errors.put(exc)
            except Exception:  # an exception that does not pickle
                self._errors.put(RuntimeError(f"{type(exc).__name__}: {exc}"))
            self._stop()
            raise SystemExit(1) from None

    def _stop(self) -> None:
        """No process starts another job."""
        if self._next is None:
            self._i = len(self.jobs)
        else:
            with self._next.get_lock():
                self._next.value = len(self.jobs)

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        """On an exception in the caller: start no more jobs, wait for the helpers (they write into
        the caller's folders, which its own clean-up is about to remove)."""
        if kind is not None:
            self._stop()
            for p in self.procs:
                p.join()
        return False

    def finish(self) -> list[str]:
        """Draw the remaining jobs here, wait for the helpers; returns the job names (in job order)."""
        try:
            self._drain()
        except BaseException:
            self._stop()
            raise
        finally:
            for p in self.procs:
                p.join()
        if self.procs:
            if not self._errors.empty():
                raise self._errors.get()
            bad = [p.exitcode for p in self.procs if p.exitcode != 0]
            if bad:
                raise RuntimeError(f"a figure process ended with exit code {bad[0]}")
        return [name for name, _ in self.jobs]


def draw_all(jobs, helpers: int | None = None, preload=()) -> list[str]:
    """Draw every job (name, function) on the available cores; returns the names. ``preload``: modules the
    jobs import, imported before the helpers are forked (e.g. :data:`PRELOAD`), so each is imported once."""
    return Drawing(jobs, helpers, preload).finish()


def _import(modules) -> None:
    import importlib

    for name in modules:
        importlib.import_module(name)


def _warm_up() -> None:
    """Load the font and build the mathtext parser once, before the helpers are forked (they inherit them)."""
    from mecanum.analysis.canvas import new_figure

    fig, ax = new_figure(figsize=(1, 1), dpi=10)
    ax.set_yscale("log")
    ax.set_ylim(1e-3, 1e3)
    fig.canvas.draw()


class DrawingProcess:
    """A process that imports ``preload`` now and draws the jobs :meth:`start` hands it later.

    It forks at once (before the caller computes what is drawn); :meth:`start` sends it
    ``make_jobs`` and its arguments (a module-level function and picklable data), it builds the
    (name, function) jobs from them and draws them on every core (:class:`Drawing`, its own
    helpers forked from it, so they inherit its imports); :meth:`finish` returns the names or
    re-raises its failure. Without fork (not Linux) or on one core, :meth:`finish` draws in the
    caller. Use it as a context manager: leaving the block early stops the process.
    """

    def __init__(self, preload=PRELOAD, helpers: int | None = None):
        self._conn = self._job = None
        self.pid = None
        self._helpers = cores() - 1 if helpers is None else helpers
        if self._helpers < 1 or not sys.platform.startswith("linux"):
            return
        from multiprocessing.connection import Pipe

        down, self._send = Pipe(duplex=False)  # (reader, writer): the jobs go down, the answer comes up
        self._conn, up = Pipe(duplex=False)
        parent = os.getpid()
        for stream in (sys.stdout, sys.stderr):  # a child must not write the caller's buffered text again
            stream.flush()
        pid = os.fork()
        if pid == 0:  # the drawing process; it never returns from here
            code = 1
            try:
                self._send.close()
                self._conn.close()
                die_with_parent(parent)
                code = _serve(down, up, preload, self._helpers)
            finally:
                os._exit(code)
        down.close()
        up.close()
        self.pid = pid

    def start(self, make_jobs, *args) -> None:
        """Draw ``make_jobs(*args)`` (a list of (name, zero-argument function)) in the drawing process."""
        import pickle

        self._job = (make_jobs, args)
        if self._conn is not None:
            try:
                data = pickle.dumps(self._job, protocol=pickle.HIGHEST_PROTOCOL)
            except Exception:  # noqa: BLE001 - data that does not pickle (a custom controller's info): draw here
                self._job = None
                self.__exit__(None, None, None)
                self._job = (make_jobs, args)
                return
            _room_for(self._send, len(data))  # so that this process goes on while the other still imports
            self._send.send_bytes(data)

    def finish(self) -> list[str]:
        """Wait for the drawing; returns the job names (in job order), or raises what failed there."""
        if self._conn is None:
            make_jobs, args = self._job
            return draw_all(make_jobs(*args), helpers=0)
        try:
            kind, value = self._conn.recv()
        except EOFError:
            kind, value = "error", RuntimeError("the drawing process ended without a word")
        self._reap()
        if kind == "error":
            raise value
        return value

    def _reap(self) -> None:
        self._send.close()
        self._conn.close()
        self._conn = None
        os.waitpid(self.pid, 0)

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        if self._conn is not None:  # never started or not finished: stop it, wait for it (and its helpers,
            import signal  # which write into the caller's folders: its clean-up is about to remove them)

            os.kill(self.pid, signal.SIGTERM if self._job is not None else signal.SIGKILL)  # unstarted: wrote nothing
            self._job = None
            self._reap()
        return False


def _room_for(conn, size: int) -> None:
    """Grow the pipe under ``conn`` to hold ``size`` bytes (Linux F_SETPIPE_SZ, up to the system's limit)."""
    try:
        import fcntl

        with open("/proc/sys/fs/pipe-max-size", encoding="ascii") as fh:
            limit = int(fh.read())
        fcntl.fcntl(conn.fileno(), getattr(fcntl, "F_SETPIPE_SZ", 1031), min(size + 65536, limit))
    except (OSError, ValueError):  # pragma: no cover - not Linux: the send waits for the reader
        pass


def _stopped(signum, frame):
    raise SystemExit(1)


def _serve(down, up, preload, helpers: int) -> int:
    """The drawing process' life: import, warm up, wait for the jobs, draw, answer. Returns the exit code."""
    import signal

    signal.signal(signal.SIGTERM, _stopped)  # the caller stops us: Drawing starts no more jobs, joins its helpers
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the caller's to handle; it stops us
    _import(preload)
    _warm_up()
    try:
        make_jobs, args = down.recv()
    except EOFError:  # the caller went on without figures
        return 0
    try:
        up.send(("ok", Drawing(make_jobs(*args), helpers).finish()))
    except BaseException as exc:  # noqa: BLE001 - handed to the caller, which raises it
        try:
            up.send(("error", exc))
        except Exception:  # an exception that does not pickle
            up.send(("error", RuntimeError(f"{type(exc).__name__}: {exc}")))
        return 1
    return 0
