"""A parameter study of dampers on Dask: a user's grid of (beta, A), one OHAM fit per damper,
gathered into a table.

    python examples/dask_sweep.py                      # a LocalCluster on this machine
    python examples/dask_sweep.py --scheduler tcp://head:8786 --out sweep.csv   # a cluster

The same code runs on a laptop's LocalCluster and on a cluster's scheduler: each task sends a
damper's numbers (a dict) to a worker, the worker imports oham, fits, and sends back one row.
Rows come back in the grid's order whatever the workers' order, and each row is what a
sequential call gives (the fits are deterministic). docs/scaling.md puts this beside the same
study as a Slurm job array of `oham sweep --part K/N`.
"""

from __future__ import annotations

import argparse
import csv
import io
import itertools

# The paper's §4 damper; the grid varies the yield force beta and the amplitude A.
BASE = dict(c=0.1, mu=20.0, alpha=1.0, beta=0.1, f0=0.1, A=5.0, v0=0.1)
COLUMNS = ["beta", "A", "complete", "t_reached", "pieces", "stuck_pieces", "max_error",
           "estimate", "J", "fits", "error"]


def grid(betas, amplitudes, base=BASE):
    """The dampers of a (beta, A) grid, as plain dicts (what travels to the workers)."""
    return [dict(base, beta=b, A=a) for b, a in itertools.product(betas, amplitudes)]


def fit_row(values: dict, t_end: float = 10.0, refine: float = 1e-9) -> dict:
    """One damper: its OHAM fit on [0, t_end] summarised as a table row (runs on a worker)."""
    import oham  # on the worker

    row = {"beta": values["beta"], "A": values["A"]}
    try:
        f = oham.fit(oham.Model(**values), t_end, refine=refine)
        error = ""
    except oham.ComputationError as e:  # a fit that stopped early: report how far it got
        if e.partial is None:
            return {**row, "complete": False, "t_reached": e.t_reached, "error": str(e)}
        f, error = e.partial, str(e)
    return {
        **row,
        "complete": f.complete,
        "t_reached": f.t_reached,
        "pieces": len(f.pieces),
        "stuck_pieces": sum(p.kind == "stuck" for p in f.pieces),
        "max_error": f.max_error,
        "estimate": f.estimate,
        "J": f.J,
        "fits": f.fits,
        "error": error,
    }


def sweep(client, dampers, t_end: float = 10.0, refine: float = 1e-9) -> list[dict]:
    """Fit every damper on the client's cluster; the rows in the dampers' order."""
    futures = client.map(fit_row, dampers, t_end=t_end, refine=refine, pure=False)
    return client.gather(futures)


def table(rows: list[dict]) -> str:
    """The rows as CSV."""
    out = io.StringIO()
    w = csv.DictWriter(out, fieldnames=COLUMNS, restval="", lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return out.getvalue()


def main() -> None:
    from dask.distributed import Client, LocalCluster

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scheduler", help="address of a running scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster workers")
    ap.add_argument("--betas", type=float, nargs="+", default=[0.05, 0.1, 0.2, 0.3])
    ap.add_argument("--amplitudes", type=float, nargs="+", default=[2.0, 5.0])
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--refine", type=float, default=1e-9)
    ap.add_argument("--out", help="write the table here (default: standard output)")
    args = ap.parse_args()

    dampers = grid(args.betas, args.amplitudes)
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        # One thread per worker process: each fit already runs its multistart on all cores.
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1,
                               dashboard_address=None)
        client = Client(cluster)
    with client:
        text = table(sweep(client, dampers, args.t_end, args.refine))
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
    else:
        print(text, end="")


if __name__ == "__main__":
    main()
