"""Makes docs/python/sticking.png, the figure of docs/python.md's sticking case.

    python docs/python/sticking_figure.py        # needs oham (pip install ./crates/oham-py) and matplotlib
"""

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import oham  # noqa: E402

m = oham.Model(c=0.1, mu=20.0, alpha=1.0, beta=0.5, f0=0.1, A=2.0, v0=0.0)
s = oham.simulate(m, t_end=8.0, dt=0.01)
f = oham.fit(m, t_end=8.0, refine=1e-9)

fig, (ax, err) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True,
                              gridspec_kw={"height_ratios": [3, 1.4]})
ax.plot(s.t, s.x, color="0.6", lw=3, label="reference (DOP853)")
ax.plot(f.t, f.x, color="C0", lw=1.2, label="OHAM, refined mode")
for p in f.pieces:
    if p.kind == "stuck":
        a, b = p.interval
        ax.axvspan(a, b, color="C1", alpha=0.15, lw=0)
        ax.text((a + b) / 2, p.parameters["x_s"], "stuck", ha="center", va="bottom", color="C1")
for e in s.events:
    if e.kind == "reversal":
        ax.plot(e.t, e.x, "k.", ms=4)
ax.set_ylabel("x")
ax.set_title("A damper that sticks: β = 0.5, A = 2 (reversals as dots)")
ax.legend(loc="upper right")
err.semilogy(f.t, np.maximum(np.abs(f.x - f.reference), 1e-17), color="C3", lw=0.8)
for p in f.pieces:
    err.axvline(p.interval[0], color="0.85", lw=0.5)
err.set_ylabel("|x̄ − x_ref|")
err.set_xlabel("t (dimensionless)")
fig.tight_layout()
out = pathlib.Path(__file__).with_name("sticking.png")
fig.savefig(out, dpi=110)
print(out)
