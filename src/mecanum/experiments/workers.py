"""The bench's worker processes: tasks run side by side in forked processes, their answers taken in order.

:func:`forked_map` forks a pool of ``workers`` processes (multiprocessing's fork context), each of
which runs ``prepare()`` once and then ``work(i)`` for the task numbers handed to it, one at a time
(``chunksize=1``: whole (trajectory, profile) blocks of the bench); the answers come back in task
order, whatever order the workers finish in. The workers inherit ``work`` and ``prepare`` (and
everything they close over) through the fork: only the task number and the answer are pickled.

A worker ignores Ctrl-C (the parent handles it and stops the pool), is killed with its parent
(PR_SET_PDEATHSIG), and a worker that dies (killed, out of memory) fails the iteration instead of
leaving it waiting forever for the lost task (:func:`watched`). docs/decisions.md#bench-workers.
"""

from __future__ import annotations

import contextlib
import os

__all__ = ["forked_map", "watched"]

_TASK: list = []  # (prepare, work) of the pool being run: what a forked worker inherits


@contextlib.contextmanager
def forked_map(work, count: int, workers: int, prepare=None):
    """An iterator of ``work(i)`` for ``i`` in ``range(count)``, in order, computed in ``workers`` processes
    forked on entering (each calls ``prepare()`` first, if given); the pool is stopped on leaving."""
    import multiprocessing

    _TASK[:] = [(prepare, work)]
    ctx = multiprocessing.get_context("fork")
    started = ctx.SimpleQueue()  # each worker's pid as it starts: a replaced (dead) worker shows as one more
    pool = ctx.Pool(workers, initializer=_worker_start, initargs=(os.getpid(), started))
    try:
        yield watched(pool.imap(_worker_task, range(count), chunksize=1), started, workers)
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()
        _TASK.clear()


def watched(results, started, workers: int, poll: float = 0.5):
    """``results`` (a pool's imap) in order, failing instead of waiting forever when a worker died: the
    pool starts a new worker in its place and never answers the lost task."""
    import errno
    import multiprocessing

    pids: set = set()
    while True:
        try:
            yield results.next(timeout=poll)
        except StopIteration:
            return
        except multiprocessing.TimeoutError:
            while not started.empty():
                pids.add(started.get())
            if len(pids) > workers:
                raise OSError(errno.ECHILD, "bench: a worker process ended unexpectedly (killed, or out of "
                                            "memory); nothing was written; --workers 1 runs the bench in one "
                                            "process") from None


def _worker_start(parent: int, started) -> None:
    import signal

    from mecanum.analysis.drawing import die_with_parent

    started.put(os.getpid())

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the bench, which stops the pool
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    die_with_parent(parent)
    prepare = _TASK[0][0]
    if prepare is not None:
        prepare()


def _worker_task(i: int):
    return _TASK[0][1](i)
