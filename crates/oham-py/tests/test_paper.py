"""Every function on the paper's case, against the Rust CLI bit for bit."""

import numpy as np
import pytest

import oham
from conftest import PAPER, model_toml


def test_model_keeps_its_values_and_reprs_like_a_dataclass(paper):
    for k, v in PAPER.items():
        assert getattr(paper, k) == v
    assert paper.law == "paper"
    assert paper.c0 is None and paper.added_mass is None and paper.t_end is None
    assert repr(paper) == (
        "Model(c=0.1, mu=20.0, alpha=1.0, beta=0.1, f0=0.1, A=5.0, v0=0.1, law='paper')"
    )
    assert paper.to_dict() == PAPER
    assert oham.Model(**PAPER) == paper
    assert oham.Model(**{**PAPER, "beta": 0.2}) != paper


def test_simulate_is_the_cli_bit_for_bit(paper, cli):
    s = oham.simulate(paper, t_end=10.0, dt=0.005)
    ref = cli.simulate(model_toml(PAPER, 10.0), "--dt", "0.005")
    assert s.to_dict() == ref
    for k in "txvy":
        arr = getattr(s, k)
        assert isinstance(arr, np.ndarray) and arr.dtype == np.float64
        assert arr.tolist() == ref[k]
    assert [e.to_dict() for e in s.events] == ref["events"]
    assert s.stats == ref["stats"]
    assert s.t[0] == 0.0 and s.t[-1] == 10.0 and len(s.t) == 2001
    assert s.x[0] == PAPER["A"] and s.v[0] == PAPER["v0"]


def test_simulate_rk4_is_the_cli_bit_for_bit(paper, cli):
    s = oham.simulate(paper, 4.0, dt=0.1, method="rk4", h=0.01)
    ref = cli.simulate(model_toml(PAPER, 4.0), "--dt", "0.1", "--method", "rk4", "--h", "0.01")
    assert s.to_dict() == ref
    assert s.stats["method"] == "rk4"


def test_simulate_csv_is_the_cli_csv(paper, cli, tmp_path):
    s = oham.simulate(paper, 2.0, dt=0.25)
    p = tmp_path / "c.toml"
    p.write_text(model_toml(PAPER, 2.0))
    assert s.to_csv() == cli.run("simulate", str(p), "--dt", "0.25")


def test_fit_is_the_cli_bit_for_bit(paper_fit, paper_fit_cli):
    f = paper_fit
    ref, _ = paper_fit_cli
    assert f.to_dict() == ref
    assert f.complete and f.error is None and f.t_reached == 10.0
    assert f.t.tolist() == ref["grid"]
    assert f.x.tolist() == ref["x"]
    assert f.reference.tolist() == ref["reference_x"]
    assert f.max_error == ref["max_abs_error"]
    assert f.estimate == ref["estimated_max_abs_error"]
    assert f.J == ref["J"]
    assert f.fits == ref["fits"]
    assert f.settings == ref["settings"]
    assert [e.to_dict() for e in f.events] == ref["events"]
    assert [e.to_dict() for e in f.reference_events] == ref["reference_events"]
    assert len(f.pieces) == len(ref["segments"])
    for p, s in zip(f.pieces, ref["segments"]):
        assert p.to_dict() == s
        assert list(p.interval) == s["interval"]
        assert list(p.parameters.items()) == [tuple(kv) for kv in s["params"]]
        assert p.J == s["J"] and p.solved == s["solved"] and p.kind == s["kind"]
        assert p.max_error == s["max_abs_error"] and list(p.start) == s["start"]


def test_fit_exports_are_the_cli_exports(paper_fit, paper_fit_cli, cli):
    _, path = paper_fit_cli
    for lang, method in [("latex", "to_latex"), ("mathematica", "to_mathematica"),
                         ("text", "to_text"), ("python", "to_python")]:
        assert getattr(paper_fit, method)(digits=12) == cli.run(
            "export", str(path), "--format", lang, "--digits", "12"
        )
    assert paper_fit.to_latex().startswith("\\bar{x}(t) = \\begin{cases}")


def test_fit_report_is_consistent(paper_fit):
    f = paper_fit
    # The error is measured on the grid against the reference.
    assert f.max_error == float(np.max(np.abs(f.x - f.reference)))
    # The pieces tile [0, t_end] in order and start where the motion starts.
    iv = [p.interval for p in f.pieces]
    assert iv[0][0] == 0.0 and iv[-1][1] == 10.0
    assert all(a[1] == b[0] for a, b in zip(iv, iv[1:]))
    assert f.pieces[0].start == (PAPER["A"], PAPER["v0"])
    # J is the sum of the ansatz pieces' J, in order (as the library sums).
    assert f.J == sum(p.J for p in f.pieces if p.kind == "ansatz")
    # Every ansatz piece has the grid family's 18 parameters.
    assert all(len(p.parameters) == 18 for p in f.pieces if p.kind == "ansatz")
    assert "Fit(complete=True" in repr(f) and "Piece(interval=(0.0, " in repr(f.pieces[0])


def test_eval_is_the_function_the_report_sampled(paper_fit):
    f = paper_fit
    assert np.array_equal(f.eval(f.t), f.x)
    # Any shape in, the same shape out; a number in, a number out.
    grid = f.t[:12].reshape(3, 4)
    assert f.eval(grid).shape == (3, 4)
    assert np.array_equal(f.eval(grid), f.x[:12].reshape(3, 4))
    assert isinstance(f.eval(2.5), float) and f.eval(2.5) == f.eval(np.array([2.5]))[0]
    assert f.eval([0.0]) == [PAPER["A"]]  # the initial condition holds exactly
    with pytest.raises(oham.InputError) as e:
        f.eval(np.array([1.0, 10.5]))
    assert e.value.field == "t"


def test_fit_with_breakpoints_and_eq40_is_the_cli(paper, cli):
    f = oham.fit(paper, 2.0, breakpoints=[0, 1.0, 2.0], ansatz="eq40", starts=4)
    ref, _ = cli.fit(model_toml(PAPER, 2.0, 'breakpoints = [0.0, 1.0, 2.0]\nansatz = "eq40"\nstarts = 4'))
    assert f.to_dict() == ref
    assert [p.interval for p in f.pieces] == [(0.0, 1.0), (1.0, 2.0)]
    assert [k for k, _ in ref["segments"][0]["params"]] == list(f.pieces[0].parameters)


def test_from_toml_uses_the_files_time_and_fit(tmp_path, paper, cli):
    p = tmp_path / "m.toml"
    p.write_text(model_toml(PAPER, 3.0, "refine = 1e-8\nansatz = { degree = 1, rates = [1.0], harmonics = [1, 2] }"))
    m = oham.Model.from_toml(p)
    assert m == paper and m.t_end == 3.0
    f = oham.fit(m)
    ref, _ = cli.fit(p.read_text())
    assert f.to_dict() == ref
    assert f.settings["grid"] == {"degree": 1, "rates": [1.0], "harmonics": [1, 2]}
    # Keywords replace the file's [fit] table, t_end its [time].
    g = oham.fit(m, 2.0, refine=1e-7)
    assert g.t_reached == 2.0 and g.settings["tol_per_length"] == 1e-7
    assert g.settings["ansatz"] == "grid" and g.settings["grid"]["degree"] == 2
    assert oham.simulate(m).t[-1] == 3.0


def test_from_dimensional_scales_by_eq28(cli, tmp_path):
    # m = k = 1: the dimensional case is the dimensionless one (c = c̄ / (2√(km))).
    m = oham.Model.from_dimensional(m=1.0, c_bar=0.2, mu_bar=20.0, k=1.0, alpha=1.0,
                                    beta=0.1, f0=0.1, A=5.0, v0_bar=0.1)
    assert m == oham.Model(**PAPER)
    # m = 4, k = 9: ω_n = 3/2, c = c̄/12, μ = μ̄·2/3, v0 = v̄0·2/3 (to rounding).
    d = oham.Model.from_dimensional(m=4.0, c_bar=1.2, mu_bar=30.0, k=9.0, alpha=1.0,
                                    beta=0.1, f0=0.1, A=5.0, v0_bar=0.3)
    eps = 4 * np.finfo(float).eps
    assert d.c == pytest.approx(0.1, rel=eps) and d.mu == pytest.approx(20.0, rel=eps)
    assert d.v0 == pytest.approx(0.2, rel=eps)
    # The same numbers as the CLI's [dimensional] table.
    p = tmp_path / "d.toml"
    p.write_text("[dimensional]\nm = 4.0\nc_bar = 1.2\nmu_bar = 30.0\nk = 9.0\nalpha = 1.0\n"
                 "beta = 0.1\nf0 = 0.1\nA = 5.0\nv0_bar = 0.3\n[time]\nt_end = 2.0\n")
    assert oham.simulate(d, 2.0, dt=0.5).to_dict() == cli.simulate(p.read_text(), "--dt", "0.5")
    assert oham.Model.from_toml(p) == d


def test_other_laws_reach_the_library(cli):
    hb = dict(PAPER, law="herschel-bulkley", consistency=0.05, flow_index=2.0, c0=0.02)
    m = oham.Model(**hb)
    assert m.law == "herschel-bulkley" and m.flow_index == 2.0 and m.c0 == 0.02
    assert m.to_dict() == hb
    assert oham.simulate(m, 3.0, dt=0.5).to_dict() == cli.simulate(model_toml(hb, 3.0), "--dt", "0.5")
    b = oham.Model(**dict(PAPER, law="bingham", c0=0.05, added_mass=0.2))
    assert b.law == "bingham" and b.added_mass == 0.2
    assert oham.simulate(b, 1.0).x[-1] != oham.simulate(oham.Model(**PAPER), 1.0).x[-1]
