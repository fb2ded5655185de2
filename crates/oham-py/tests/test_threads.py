"""The GIL is released during computations: threads run fits in parallel, with the results of
sequential calls."""

import sys
import threading
from concurrent.futures import ThreadPoolExecutor

import oham
from conftest import PAPER

DAMPERS = [dict(PAPER, beta=b, A=a) for b, a in [(0.1, 5.0), (0.2, 3.0), (0.05, 2.0), (0.3, 4.0)]]


def one_fit(values):
    return oham.fit(oham.Model(**values), 3.0, refine=1e-9).to_dict()


def one_simulation(values):
    return oham.simulate(oham.Model(**values), 5.0, dt=0.01).to_dict()


def test_thread_parallel_fits_equal_sequential_ones():
    sequential = [one_fit(v) for v in DAMPERS]
    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(one_fit, DAMPERS))
    assert parallel == sequential


def test_thread_parallel_simulations_equal_sequential_ones():
    sequential = [one_simulation(v) for v in DAMPERS * 2]
    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(one_simulation, DAMPERS * 2))
    assert parallel == sequential


def test_python_runs_while_a_fit_computes():
    # With a switch interval of 1000 s the interpreter never takes the GIL from a thread: it
    # changes hands only where a thread gives it up (a wait, or the extension releasing it).
    # If the fit held the GIL, this thread could look only after the worker had finished and
    # set the result; with the GIL released it looks while the fit runs.
    started = threading.Event()

    def work():
        started.set()
        return oham.fit(oham.Model(**PAPER), 10.0, refine=1e-9)

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1000.0)
    try:
        with ThreadPoolExecutor(max_workers=1) as pool:
            future = pool.submit(work)
            started.wait()
            seen_running = not future.done()
            assert future.result().complete
    finally:
        sys.setswitchinterval(interval)
    assert seen_running
