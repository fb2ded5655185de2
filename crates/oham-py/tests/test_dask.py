"""The Dask example (examples/dask_sweep.py) on a small sweep with a LocalCluster."""

import csv
import importlib.util
import io

from dask import distributed

from conftest import REPO


def load_example():
    spec = importlib.util.spec_from_file_location("dask_sweep", REPO / "examples" / "dask_sweep.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_dask_sweep_on_a_local_cluster_equals_sequential_fits():
    ex = load_example()
    dampers = ex.grid([0.1, 0.4], [2.0, 3.0])
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        rows = ex.sweep(client, dampers, t_end=3.0, refine=1e-8)
    sequential = [ex.fit_row(d, t_end=3.0, refine=1e-8) for d in dampers]
    assert rows == sequential
    assert [(r["beta"], r["A"]) for r in rows] == [(0.1, 2.0), (0.1, 3.0), (0.4, 2.0), (0.4, 3.0)]
    assert all(r["complete"] and r["t_reached"] == 3.0 for r in rows)
    parsed = list(csv.DictReader(io.StringIO(ex.table(rows))))
    assert [float(r["max_error"]) for r in parsed] == [r["max_error"] for r in rows]
