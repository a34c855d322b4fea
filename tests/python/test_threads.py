"""World.step releases the GIL: another Python thread makes progress while C runs."""
import sys
import threading
import time

import numpy as np
import pytest

import mpm


def _progress_inside(call):
    """Run call() in this thread while a busy Python thread counts; return how many of its
    iterations fell in the middle half of the call (timestamps every 64 iterations)."""
    stamps = []
    stop = threading.Event()
    started = threading.Event()

    def busy():
        i = 0
        started.set()
        while not stop.is_set():
            i += 1
            if i % 64 == 0:
                stamps.append(time.perf_counter())

    th = threading.Thread(target=busy, daemon=True)
    th.start()
    started.wait()
    time.sleep(0.01)
    t0 = time.perf_counter()
    call()
    t1 = time.perf_counter()
    stop.set()
    th.join()
    lo, hi = t0 + 0.25 * (t1 - t0), t1 - 0.25 * (t1 - t0)
    return sum(lo < s < hi for s in stamps), t1 - t0


def _long_step_world():
    w = mpm.World(threads=1)  # leave a core for the busy thread
    w.add_rect(0.05, 0.05, 0.6, 0.6)
    return w


def test_step_releases_the_gil():
    with _long_step_world() as w:
        dt = 0.02
        while True:  # make the step last >= 0.2 s whatever the machine speed
            t = time.perf_counter()
            w.step(dt)
            if time.perf_counter() - t >= 0.2 or dt > 10:
                break
            dt *= 2
        inside, took = _progress_inside(lambda: w.step(dt))
        assert took >= 0.1
        assert inside > 0, "no Python thread progress during a %.2f s step: the GIL was held" % took


@pytest.mark.skipif(not getattr(sys, "_is_gil_enabled", lambda: True)(), reason="free-threaded Python")
def test_the_probe_detects_a_gil_holding_call():
    # control: a long C call that keeps the GIL (builtin sum over a range) shows no progress,
    # so the test above would fail if step held the GIL
    n = 10 ** 6
    while True:
        t = time.perf_counter()
        sum(range(n))
        if time.perf_counter() - t >= 0.2:
            break
        n *= 2
    inside, took = _progress_inside(lambda: sum(range(n)))
    assert took >= 0.1 and inside == 0


def test_other_thread_calls_on_the_same_world_wait_for_the_step():
    # C allows one thread per world at a time: a second thread's call waits for the step
    with _long_step_world() as w:
        w.step(0.01)
        seen = {}

        def reader():
            deadline = time.perf_counter() + 30
            while not w._lock.locked():  # wait until the main thread is inside step()
                if time.perf_counter() > deadline:
                    return
            seen["time"] = w.time  # must block until the step is over
            seen["positions"] = w.positions().shape

        t_before = w.time
        th = threading.Thread(target=reader)
        th.start()
        w.step(0.05)
        t_after = w.time
        th.join()
        assert t_after > t_before
        assert seen["time"] == t_after and seen["positions"] == (len(w), 2)


def test_two_worlds_step_in_parallel_threads_deterministically():
    def run(out, key):
        with mpm.World(grid=(48, 48), cell_size=1 / 48, threads=1) as w:
            w.add_rect(0.1, 0.1, 0.4, 0.5, material=mpm.SAND, seed=key)
            for _ in range(20):
                w.step(1 / 120)
            out[key] = (w.state_hash(), w.positions())

    seq, par = {}, {}
    run(seq, 1)
    run(seq, 2)
    ths = [threading.Thread(target=run, args=(par, k)) for k in (1, 2)]
    for t in ths:
        t.start()
    for t in ths:
        t.join()
    for k in (1, 2):
        assert par[k][0] == seq[k][0] and np.array_equal(par[k][1], seq[k][1])
    assert seq[1][0] != seq[2][0]
