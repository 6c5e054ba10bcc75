"""The deflation traced in a forked process beside the inflation (issue 8): same numbers, safe fallback."""
import os
import time

import numpy as np
import pytest

import continuation.forked as forked
import shells
from continuation import Branch

pytestmark = pytest.mark.skipif(not forked.can_fork(), reason="needs Linux and two CPUs")


def _same(a, b) -> bool:
    if a.dtype.kind == "f":
        return np.array_equal(a, b, equal_nan=True)
    return np.array_equal(a, b)


def _branch_with_problems(keys):
    branch = Branch()
    branch.problems = list(keys)
    return branch


def test_the_child_branch_comes_back_with_its_problems_rebuilt_and_its_progress_relayed():
    def run(report, emit):
        for p in (0.9, 0.8):
            report(p)
            emit(("item", p))
        return _branch_with_problems(["N=16", "N=24"])

    seen, items = [], []
    child = forked.ForkedRun(run, to_key=lambda problem: problem.lower(), from_key=lambda key: ("rebuilt", key),
                             progress=True)
    branch = child.result(seen.append, on_item=items.append)
    assert seen == [0.9, 0.8] and items == [("item", 0.9), ("item", 0.8)]
    assert branch.problems == [("rebuilt", "n=16"), ("rebuilt", "n=24")]


@pytest.mark.parametrize("failure", ["raises", "dies"])
def test_a_failing_child_gives_none_with_a_warning(failure):
    def run(report, emit):
        if failure == "dies":
            os._exit(3)
        raise ArithmeticError("no branch today")

    child = forked.ForkedRun(run, to_key=str, from_key=str)
    with pytest.warns(RuntimeWarning, match="no branch today" if failure == "raises" else "without a result"):
        assert child.result() is None


@pytest.fixture(scope="module")
def serial_trace():
    scene = shells.Scene(shells.NeoHooke(alpha=1.0), 0.5)
    return scene, shells.trace(scene, stretch_max=2.0, pressure_stop=1e-4)


def test_the_parallel_trace_is_the_serial_one_bit_for_bit(serial_trace):
    scene, serial = serial_trace
    parallel = shells.trace(scene, stretch_max=2.0, pressure_stop=1e-4, parallel=True)
    a, b = serial.dataset, parallel.dataset
    assert list(a.data_vars) == list(b.data_vars) and a.sizes == b.sizes
    assert [name for name in list(a.data_vars) + list(a.coords) if not _same(a[name].values, b[name].values)] == []
    assert {k: str(v) for k, v in a.attrs.items()} == {k: str(v) for k, v in b.attrs.items()}
    # the deflation's problems are usable in this process
    assert [p.n for p in parallel.deflation.problems] == [p.n for p in serial.deflation.problems]


def test_a_failed_child_leaves_the_deflation_to_this_process(serial_trace, monkeypatch):
    scene, serial = serial_trace

    def broken_child(send, run, to_key, progress):
        send.send(("error", "simulated failure"))
        send.close()

    monkeypatch.setattr(forked, "_child", broken_child)
    with pytest.warns(RuntimeWarning, match="simulated failure"):
        again = shells.trace(scene, stretch_max=2.0, pressure_stop=1e-4, parallel=True)
    assert _same(again.dataset.pressure.values, serial.dataset.pressure.values)
    assert again.deflation.stop_reason == serial.deflation.stop_reason


def test_idle_work_runs_while_waiting_and_cannot_break_the_result():
    def run(report, emit):
        return _branch_with_problems([1])

    calls = []
    child = forked.ForkedRun(run, to_key=int, from_key=int)
    assert child.result(idle=lambda: calls.append("idle")).problems == [1]
    assert calls in ([], ["idle"])  # not called if the result was already there

    def failing_idle():
        raise ImportError("no writer here")

    def slow(report, emit):
        time.sleep(0.2)
        emit("an item")
        return _branch_with_problems([2])

    def failing_on_item(item):
        raise ValueError(item)

    child = forked.ForkedRun(slow, to_key=int, from_key=int)
    assert child.result(idle=failing_idle, on_item=failing_on_item).problems == [2]


def test_a_child_emitting_more_than_the_pipe_holds_does_not_stall_while_this_process_works():
    def run(report, emit):
        for k in range(40):
            emit(np.full(2000, float(k)))  # 16 kB each: 640 kB, ten times a pipe's buffer
        return _branch_with_problems([3])

    child = forked.ForkedRun(run, to_key=int, from_key=int)
    deadline = time.monotonic() + 5.0
    while child._early is None and time.monotonic() < deadline:  # this process "works", reading now and then
        time.sleep(0.01)
        child.poll()
    assert child._early is not None and child._early[0] == "done"  # the child finished meanwhile
    items = []
    assert child.result(on_item=items.append).problems == [3]
    assert [float(item[0]) for item in items] == [float(k) for k in range(40)]


def test_points_whose_records_did_not_arrive_are_recorded_at_the_end(serial_trace, monkeypatch):
    """The parent records every point the child emitted; one it has no record of (e.g. replaced
    after it was emitted) is recorded from its refined solution at the end, with the same numbers."""
    scene, serial = serial_trace
    take = forked.ForkedRun._take

    def drop_items(self, message, report):
        return False if message[0] == "item" else take(self, message, report)

    monkeypatch.setattr(forked.ForkedRun, "_take", drop_items)
    again = shells.trace(scene, stretch_max=2.0, pressure_stop=1e-4, parallel=True).dataset
    a = serial.dataset
    assert list(a.data_vars) == list(again.data_vars)
    assert [name for name in a.data_vars if not _same(a[name].values, again[name].values)] == []
