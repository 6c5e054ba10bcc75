"""Run one continuation in a forked child process while the caller runs another (issue 8).

A trace through a reference state is two independent branches (e.g. inflation and deflation).
On a machine with two free cores the second can run in a child forked from this process: the
child inherits everything already built (compiled functions, caches), so it starts at once,
and it returns its :class:`~continuation.results.Branch` through a pipe.  The numbers are those
of the same run in this process, bit for bit (the same code on the same inputs).

Only where it is safe and useful (:func:`can_fork`): the platform forks (Linux), two CPUs are
available to this process, and this process may have children (a daemonic pool worker may
not).  Fork before starting threads (e.g. a progress bar's monitor thread).

The child's :attr:`Branch.problems` (compiled functions, not picklable) travel as keys
(``to_key(problem)``) and are rebuilt in the parent (``from_key(key)``).  Whatever goes wrong
in the child (an exception, a crash, an unreadable result) makes :meth:`ForkedRun.result`
return None with a warning, and the caller runs the branch itself.
"""
from __future__ import annotations

import gc
import multiprocessing
import os
import sys
import traceback
import warnings
from typing import Any, Callable, List, Optional, Tuple

from .results import Branch

__all__ = ["ForkedRun", "can_fork"]

#: the function run in the child: ``run(report, emit)`` returns a Branch; ``report(p)`` (None unless
#: progress is asked for) sends a parameter value, ``emit(item)`` any picklable item to the parent
BranchRun = Callable[[Optional[Callable[[float], None]], Callable[[Any], None]], Branch]


def can_fork() -> bool:
    """True where a forked child can run a branch beside this process (Linux, >= 2 CPUs, not a daemon)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - Linux always has it
        cpus = os.cpu_count() or 1
    return cpus >= 2 and not multiprocessing.current_process().daemon


class ForkedRun:
    """One branch traced in a forked child (see the module docstring).

    Parameters
    ----------
    run : callable
        ``run(report, emit) -> Branch``, called in the child: ``report(p)`` (None unless
        ``progress``) sends the parameter of a recorded point, ``emit(item)`` an item for
        ``on_item`` in this process (e.g. work this process can do while the child goes on).
    to_key, from_key : callable
        Turn a problem of the branch into a picklable key and back (in the parent).
    progress : bool
        Send progress messages (drained by :meth:`poll` and :meth:`result`).
    """

    def __init__(self, run: BranchRun, to_key: Callable[[Any], Any], from_key: Callable[[Any], Any],
                 progress: bool = False) -> None:
        self._from_key = from_key
        self._early: Optional[Tuple[str, Any]] = None
        #: items received while this process was busy (handled by result())
        self._items: List[Any] = []
        context = multiprocessing.get_context("fork")
        self._receive, send = context.Pipe(duplex=False)
        self._process = context.Process(target=_child, args=(send, run, to_key, progress), daemon=True)
        # the objects existing now are left out of the garbage collector's passes in both
        # processes while the child runs: a pass would write to (and so copy) every page the two
        # still share
        gc.freeze()
        try:
            self._process.start()
        except BaseException:
            gc.unfreeze()
            raise
        send.close()  # the child holds the sending end: EOF once it is gone

    def _take(self, message: Tuple[str, Any], report: Optional[Callable[[float], None]]) -> None:
        """Handle one message: progress passed on, an item kept, the end (result or error) kept."""
        kind, payload = message
        if kind == "progress":
            if report is not None:
                report(payload)
        elif kind == "item":
            self._items.append(payload)
        else:
            self._early = (kind, payload)

    def poll(self, report: Optional[Callable[[float], None]] = None) -> None:
        """Take the child's messages that have arrived, pass on its progress (never blocks).

        Call it now and then while this process works: a child that emits items would
        otherwise wait for the pipe to be read.
        """
        try:
            while self._early is None and self._receive.poll():
                self._take(self._receive.recv(), report)
        except (EOFError, OSError):
            return

    def result(self, report: Optional[Callable[[float], None]] = None,
               idle: Optional[Callable[[], None]] = None,
               on_item: Optional[Callable[[Any], None]] = None) -> Optional[Branch]:
        """Wait for the child's branch; None (with a warning) if the child failed.

        ``idle()``, if given, is called once before waiting (work this process would do after
        the child's result, e.g. importing what writes it); ``on_item(item)`` for every item the
        child emits, as they come.  Exceptions of both are ignored (a head start, never a
        failure).
        """
        self.poll(report)
        if self._early is None and idle is not None:
            _quietly(idle)
        try:
            while True:
                while self._items:
                    item = self._items.pop(0)
                    if on_item is not None:
                        _quietly(lambda: on_item(item))
                if self._early is not None:
                    break
                self._take(self._receive.recv(), report)
        except (EOFError, OSError) as error:
            self._early = ("error", f"the child process ended without a result ({error!r}, exit code "
                                    f"{self._process.exitcode})")
        finally:
            self._end(wait=True)
        kind, payload = self._early
        if kind != "done" or not isinstance(payload, Branch):
            warnings.warn(f"the branch traced in a forked process failed; tracing it here instead: {payload}",
                          RuntimeWarning, stacklevel=2)
            return None
        branch = payload
        branch.problems = [self._from_key(key) for key in branch.problems]
        return branch

    def cancel(self) -> None:
        """Stop the child (the caller failed or was interrupted)."""
        self._end(wait=False)

    def _end(self, wait: bool) -> None:
        """Close the pipe, reap the child (given 5 s to end by itself if ``wait``), unfreeze the collector."""
        self._receive.close()
        if wait:
            self._process.join(timeout=5.0)
        if self._process.is_alive():
            self._process.terminate()
        self._process.join(timeout=5.0)
        gc.unfreeze()


def _quietly(work: Callable[[], Any]) -> None:
    try:
        work()
    except Exception:  # noqa: BLE001 - optional work in the parent's idle time
        pass


def _child(send: Any, run: BranchRun, to_key: Callable[[Any], Any], progress: bool) -> None:
    try:
        report = (lambda p: send.send(("progress", float(p)))) if progress else None
        branch = run(report, lambda item: send.send(("item", item)))
        branch.problems = [to_key(problem) for problem in branch.problems]
        send.send(("done", branch))
    except BaseException:  # noqa: BLE001 - everything goes back to the parent, which runs the branch itself
        try:
            send.send(("error", traceback.format_exc(limit=8)))
        except Exception:  # pragma: no cover - the parent is gone
            pass
    finally:
        send.close()
        # the parent has the result: end now (no interpreter teardown, no atexit handlers of the
        # parent's registered before the fork)
        os._exit(0)
