"""Planning work shared between two processes gives what one process gives."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from mavplan.errors import InputError, PlanningError
from mavplan.planning import workers
from mavplan.planning.workers import parallel_map, worker_count

forking = pytest.mark.skipif(
    not workers.FORKING, reason="forking needs Linux: parallel_map runs in one process here"
)


@forking
def test_results_come_back_in_order_and_from_the_child(monkeypatch):
    monkeypatch.setenv(workers.WORKERS_ENV, "2")
    parent = os.getpid()

    def square(x: int) -> tuple[int, int]:
        time.sleep(0.002)  # long enough for the child to start claiming chunks too
        return x * x, os.getpid()

    out = parallel_map(square, list(range(100)), chunk=8)
    assert [v for v, _ in out] == [x * x for x in range(100)]
    ran_in = {pid for _, pid in out}
    assert parent in ran_in and len(ran_in) == 2  # some chunks ran in a forked child
    # Whole chunks go to one process.
    assert all(len({pid for _, pid in out[k : k + 8]}) == 1 for k in range(0, 100, 8))


@forking
def test_a_slow_process_takes_fewer_chunks(monkeypatch):
    """Chunks are claimed as each process gets to them: work the parent finds slow (here: every
    item it computes) goes mostly to the child."""
    monkeypatch.setenv(workers.WORKERS_ENV, "2")
    parent = os.getpid()

    def item(x: int) -> int:
        time.sleep(0.02 if os.getpid() == parent else 0.002)
        return os.getpid()

    pids = parallel_map(item, list(range(64)), chunk=4)
    assert sum(pid == parent for pid in pids) <= 16  # an every-other-chunk split gives it 32


@forking
def test_the_first_failing_item_raises_its_own_error(monkeypatch):
    monkeypatch.setenv(workers.WORKERS_ENV, "2")

    def fn(x: int) -> int:
        if x in (20, 30):  # whichever process meets them, 20 is the first in list order
            raise PlanningError(f"item {x} failed")
        return x

    with pytest.raises(PlanningError, match="item 20 failed"):
        parallel_map(fn, list(range(40)))


def test_one_worker_or_a_short_list_stays_in_this_process(monkeypatch):
    monkeypatch.setenv(workers.WORKERS_ENV, "1")
    assert worker_count() == 1
    assert {pid for pid in parallel_map(lambda _: os.getpid(), range(50))} == {os.getpid()}
    monkeypatch.setenv(workers.WORKERS_ENV, "2")
    assert parallel_map(lambda _: os.getpid(), [0], min_items=2) == [os.getpid()]


def test_a_bad_worker_setting_names_the_variable(monkeypatch):
    monkeypatch.setenv(workers.WORKERS_ENV, "two")
    with pytest.raises(InputError, match="MAVPLAN_WORKERS='two' is not a whole number"):
        worker_count()
    with pytest.raises(InputError, match="MAVPLAN_WORKERS='two'"):  # a short list too
        parallel_map(lambda x: x, [1])


@forking
@pytest.mark.parametrize("planner", ["mavplan", "bcd"])
def test_a_city_plans_the_same_in_one_process_and_in_two(monkeypatch, planner):
    """Big enough that connections (200+) and direction fits (region over 1 km²) are shared, and
    the ordering runs in the background: MAVPLAN_WORKERS, the public switch, changes nothing."""
    import numpy as np
    from shapely.geometry import box

    from mavplan.camera import footprint_imaging
    from mavplan.model import Vehicle
    from mavplan.planners import get_planner
    from mavplan.planning.path_search import PARALLEL_CONNECTIONS
    from mavplan.planning.problem import LocalObstacle, Problem

    rng = np.random.default_rng(8)  # a city whose path turns two spot sweeps in a row
    towers = []
    for _ in range(220):
        x, y = rng.uniform(0, 1400, 2)
        w, h = rng.uniform(10, 45, 2)
        towers.append(LocalObstacle(box(x, y, x + w, y + h), float(rng.choice([30.0, 150.0]))))
    problem = Problem(
        box(0, 0, 1400, 1100), tuple(towers), (-40.0, -40.0),
        footprint_imaging(40, 30, 60, 20, 70), Vehicle(), 0,
    )  # fmt: skip
    plans = {}
    for count in ("1", "2"):
        monkeypatch.setenv(workers.WORKERS_ENV, count)
        plans[count] = get_planner(planner).plan(problem)
    assert sum(leg.kind == "sweep" for leg in plans["1"].legs) >= PARALLEL_CONNECTIONS
    assert [(leg.kind, leg.points) for leg in plans["2"].legs] == [
        (leg.kind, leg.points) for leg in plans["1"].legs
    ]
    # Coordinates are floats however they were planned (the altitude was given as an int).
    assert {type(c) for plan in plans.values() for leg in plan.legs
            for p in leg.points for c in p} == {float}  # fmt: skip


def test_a_caller_running_threads_is_not_forked(monkeypatch):
    import threading

    monkeypatch.setenv(workers.WORKERS_ENV, "2")
    stop = threading.Event()
    helper = threading.Thread(target=stop.wait)
    helper.start()
    try:
        pids = parallel_map(lambda _: os.getpid(), list(range(64)), chunk=4)
    finally:
        stop.set()
        helper.join()
    assert set(pids) == {os.getpid()}


@forking
def test_a_background_call_runs_in_a_child_while_this_process_works(monkeypatch):

    monkeypatch.setenv(workers.WORKERS_ENV, "2")
    parent = os.getpid()

    def slow() -> tuple[int, list[int]]:
        time.sleep(0.3)
        return os.getpid(), [x * x for x in range(1000)]

    with workers.in_background(slow) as job:
        waited = 0
        while not job.ready():  # this process is free meanwhile
            waited += 1
            time.sleep(0.01)
        pid, squares = job.result()
    assert waited > 0 and pid != parent
    assert squares == [x * x for x in range(1000)]


@forking
def test_a_failing_background_call_raises_its_own_error_here(monkeypatch):
    monkeypatch.setenv(workers.WORKERS_ENV, "2")

    def fails() -> None:
        raise PlanningError("the order failed")

    with workers.in_background(fails) as job:
        with pytest.raises(PlanningError, match="the order failed"):
            job.result()


def test_one_worker_computes_the_background_call_when_asked(monkeypatch):
    monkeypatch.setenv(workers.WORKERS_ENV, "1")
    with workers.in_background(os.getpid) as job:
        assert job.ready()  # nothing to wait for: no extra work meanwhile
        assert job.result() == os.getpid()


@forking
def test_leaving_early_leaves_no_child_behind(monkeypatch):

    monkeypatch.setenv(workers.WORKERS_ENV, "2")
    with pytest.raises(KeyboardInterrupt):
        with workers.in_background(lambda: time.sleep(30)) as job:
            pid = job._pid
            raise KeyboardInterrupt
    with pytest.raises(ChildProcessError):  # killed and reaped, not left running
        os.waitpid(pid, os.WNOHANG)


@pytest.mark.skipif(not workers.FORKING, reason="planning forks children on Linux only")
def test_a_killed_planner_leaves_no_child_planning_on():
    """A planning process killed outright (SIGKILL: a benchmark's time limit, a user's kill -9)
    cannot reap its children; they must die with it instead of holding a core for minutes."""
    script = (
        "import os, signal, sys, time\n"
        "from mavplan.planning import workers\n"
        "job = workers.in_background(lambda: time.sleep(60))\n"
        "print(job._pid, flush=True)\n"
        "time.sleep(0.5)\n"
        "os.kill(os.getpid(), signal.SIGKILL)\n"
    )
    env = {**os.environ, workers.WORKERS_ENV: "2"}
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         env=env, timeout=30)  # fmt: skip
    assert out.returncode == -signal.SIGKILL
    child = int(out.stdout.split()[0])
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and _running(child):
        time.sleep(0.05)
    assert not _running(child)


def _running(pid: int) -> bool:
    """Alive and not a zombie (an orphan is reaped by whoever adopts it, or stays a zombie)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_planning_leaves_the_garbage_collector_as_it_found_it():
    """The planners may pause CPython's collector while they run; a caller's setting, on or off,
    is what it finds again after a plan, a failed plan too."""
    import gc

    from shapely.geometry import box

    from mavplan.camera import footprint_imaging
    from mavplan.model import Vehicle
    from mavplan.planners import get_planner
    from mavplan.planning.problem import LocalObstacle, Problem

    imaging = footprint_imaging(40, 30, 60, 20, 70)
    problem = Problem(box(0, 0, 300, 200), (), (0.0, 0.0), imaging, Vehicle(), 0)
    covered = Problem(box(0, 0, 300, 200), (LocalObstacle(box(-20, -20, 320, 220), 500.0),),
                      (0.0, 0.0), imaging, Vehicle(), 0)  # fmt: skip
    for planner in ("mavplan", "bcd", "grid", "paper"):
        assert gc.isenabled()
        get_planner(planner).plan(problem)
        assert gc.isenabled(), planner
        gc.disable()  # a caller that runs without it gets it back off
        try:
            get_planner(planner).plan(problem)
            assert not gc.isenabled(), planner
        finally:
            gc.enable()
        with pytest.raises(PlanningError):
            get_planner(planner).plan(covered)
        assert gc.isenabled(), planner  # back on after a failed plan too
