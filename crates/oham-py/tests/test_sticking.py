"""A damper that sticks: the reference's exact Filippov sticking, and a fit through it."""

import numpy as np

import oham
from conftest import STICKING, model_toml


def test_simulation_sticks_for_good(sticking, cli):
    s = oham.simulate(sticking, t_end=8.0, dt=0.01)
    kinds = [e.kind for e in s.events]
    assert "stick" in kinds
    t_stick = next(e.t for e in s.events if e.kind == "stick")
    stuck = s.t > t_stick
    # Stuck: x' = 0 exactly and x constant (no slip after: the force stays in the band).
    if "slip" not in kinds:
        assert np.all(s.v[stuck] == 0.0)
        assert np.all(s.x[stuck] == s.x[stuck][0])
    assert s.to_dict() == cli.simulate(model_toml(STICKING, 8.0), "--dt", "0.01")


def test_fit_through_sticking_is_the_cli(sticking, cli):
    f = oham.fit(sticking, t_end=8.0, refine=1e-9)
    ref, _ = cli.fit(model_toml(STICKING, 8.0, "refine = 1e-9"))
    assert f.to_dict() == ref
    stuck = [p for p in f.pieces if p.kind == "stuck"]
    assert stuck, "the fit has a stuck piece"
    p = stuck[0]
    assert list(p.parameters) == ["x_s"] and p.J == 0.0 and p.solved
    a, b = p.interval
    inside = np.linspace(a, b, 7)
    assert np.all(f.eval(inside) == p.parameters["x_s"])
    assert any(e.kind == "stick" for e in f.events)
    # The closed forms print the stuck piece as its constant.
    assert f"{p.parameters['x_s']:.10f}" in f.to_text()
