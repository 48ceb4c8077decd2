"""Long solves release the GIL, run in threads side by side, report progress through logging and
stop on Ctrl-C (KeyboardInterrupt) at the next Ceres iteration."""

import _thread
import logging
import threading
import time

import pandas as pd
import pytest

import nav


def test_solves_release_the_gil(circles, short_drive):
    done = threading.Event()
    results = []

    def solve():
        results.append(nav.optimise(calibration=circles, drive=short_drive))
        done.set()

    worker = threading.Thread(target=solve)
    ticks = 0
    start = time.perf_counter()
    worker.start()
    while not done.is_set():  # pure Python work: runs only while the solve holds no GIL
        ticks += 1
        time.sleep(0.001)
    worker.join()
    elapsed = time.perf_counter() - start
    assert results and len(results[0].series.trajectory) > 0
    # Held GIL: the loop would stand still until the solve returns (C++ never gives the GIL up by
    # itself); released, it ticks about every millisecond (a tenth of that on a loaded machine).
    assert elapsed > 0.05 and ticks > 0.1 * elapsed / 0.001, (ticks, elapsed)


def test_two_threads_give_the_results_of_one(circles, short_drive):
    alone = nav.optimise(calibration=circles, drive=short_drive)
    results = [None, None]

    def solve(i):
        results[i] = nav.optimise(calibration=circles, drive=short_drive)

    threads = [threading.Thread(target=solve, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for result in results:
        for name in ("yaw_smoother", "speed", "trajectory"):
            pd.testing.assert_frame_equal(result.series[name], alone.series[name])
        pd.testing.assert_frame_equal(result.estimates, alone.estimates)


def test_ctrl_c_interrupts_a_long_solve(default_data):
    # The full default drive: a solve of several seconds. Measure it, then interrupt one.
    start = time.perf_counter()
    nav.optimise(calibration=default_data["circles"], drive=default_data["drive"])
    full = time.perf_counter() - start
    delay = min(0.5, full / 4)
    timer = threading.Timer(delay, _thread.interrupt_main)  # as Ctrl-C: SIGINT's handler
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        nav.optimise(calibration=default_data["circles"], drive=default_data["drive"])
    interrupted = time.perf_counter() - start
    timer.join()
    assert interrupted < 0.75 * full, (interrupted, full)
    # The module is usable afterwards.
    assert len(nav.load(default_data["circles"]).imu) == 7098


def test_progress_goes_to_the_nav_logger_or_a_callback(circles, short_drive, caplog):
    with caplog.at_level(logging.DEBUG, logger="nav"):
        nav.optimise(calibration=circles, drive=short_drive)
    iterations = [r for r in caplog.records if r.name == "nav" and "Ceres iteration" in r.message]
    assert iterations and all(r.levelno == logging.DEBUG for r in iterations)
    lines = []
    nav.closed_form(calibration=circles, drive=short_drive, progress=lines.append)
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="nav"):
        nav.run(calibration=circles, drive=short_drive, figures=False, outage_solves=False)
    assert any(r.name == "nav" and r.levelno == logging.INFO for r in caplog.records)


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # reported, as meant
def test_a_failing_progress_callback_does_not_stop_the_solve(circles, short_drive):
    def fail(line):
        raise RuntimeError("callback failed")

    result = nav.run(calibration=circles, drive=short_drive, figures=False, outage_solves=False,
                     progress=fail)
    assert len(result.comparison) > 0
