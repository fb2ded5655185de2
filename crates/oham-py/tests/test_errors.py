"""Bad input for every validation rule class: the exception type and the field it names."""

import math

import numpy as np
import pytest

import oham
from conftest import PAPER, model_toml


def model(**change):
    return oham.Model(**{**PAPER, **change})


MODEL_RULES = [
    # (change, field, words of the rule)
    (dict(mu=-1.0), "mu", "> 0"),                               # must be positive
    (dict(mu=0.0), "mu", "> 0"),
    (dict(c=-0.1), "c", ">= 0"),                                # must be non-negative
    (dict(beta=-0.1), "beta", ">= 0"),
    (dict(alpha=math.nan), "alpha", "finite"),                  # must be finite
    (dict(A=math.inf), "A", "finite"),
    (dict(v0=-math.inf), "v0", "finite"),
    (dict(law="maxwell"), "law", "must be"),                    # unknown law
    (dict(c0=0.1), "c0", "does not belong"),                    # key of another law
    (dict(law="bingham"), "c0", "needs it"),                    # missing key of the law
    (dict(law="herschel-bulkley", consistency=0.1), "flow_index", "needs it"),
    (dict(law="herschel-bulkley", consistency=0.1, flow_index=0.0), "flow_index", "> 0"),
    (dict(law="bingham", c0=-1.0), "c0", ">= 0"),
    (dict(added_mass=-0.5), "added_mass", ">= 0"),
]


@pytest.mark.parametrize("change,field,rule", MODEL_RULES)
def test_model_rules(change, field, rule):
    with pytest.raises(oham.InputError) as e:
        model(**change)
    assert isinstance(e.value, ValueError)
    assert e.value.field == field
    assert rule in e.value.rule
    assert str(e.value).startswith(f"{field} = ")


def test_issue_example_names_mu():
    with pytest.raises(oham.InputError, match="mu"):
        oham.Model(c=0.1, mu=-1.0, alpha=1.0, beta=0.1, f0=0.1, A=5.0, v0=0.1)


DIMENSIONAL = dict(m=1.0, c_bar=0.2, mu_bar=20.0, k=1.0, alpha=1.0, beta=0.1, f0=0.1, A=5.0,
                   v0_bar=0.1)


@pytest.mark.parametrize("change,field", [
    (dict(m=0.0), "m"), (dict(k=-1.0), "k"), (dict(mu_bar=0.0), "mu_bar"),
    (dict(c_bar=-0.1), "c_bar"), (dict(v0_bar=math.nan), "v0_bar"), (dict(beta=-1.0), "beta"),
])
def test_dimensional_rules(change, field):
    with pytest.raises(oham.InputError) as e:
        oham.Model.from_dimensional(**{**DIMENSIONAL, **change})
    assert e.value.field == field


def test_file_errors_name_the_dotted_key(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(model_toml({**PAPER, "mu": -2.0}, 1.0))
    with pytest.raises(oham.InputError) as e:
        oham.Model.from_toml(p)
    assert e.value.field == "model.mu" and e.value.value == "-2"
    p.write_text(model_toml(PAPER, 1.0) + "colour = 3\n")           # unknown key
    with pytest.raises(oham.InputError, match="colour"):
        oham.Model.from_toml(p)
    p.write_text(model_toml(PAPER, 1.0, "starts = 0"))              # a [fit] rule in the file
    with pytest.raises(oham.InputError) as e:
        oham.Model.from_toml(p)
    assert e.value.field == "fit.starts"
    with pytest.raises(oham.InputError) as e:                       # no such file
        oham.Model.from_toml(tmp_path / "missing.toml")
    assert "missing.toml" in e.value.field


@pytest.mark.parametrize("kwargs,field", [
    (dict(t_end=-1.0), "t_end"),
    (dict(t_end=math.nan), "t_end"),
    (dict(t_end=None), "t_end"),                    # a keywords model has no [time]
    (dict(t_end=1.0, dt=0.0), "dt"),
    (dict(t_end=1.0, dt=math.inf), "dt"),
    (dict(t_end=1e9, dt=1e-3), "dt"),               # more than 10^7 samples
    (dict(t_end=1.0, method="euler"), "method"),
    (dict(t_end=1.0, rtol=0.0), "rtol"),
    (dict(t_end=1.0, method="rk4", h=-0.1), "h"),
])
def test_simulate_rules(paper, kwargs, field):
    with pytest.raises(oham.InputError) as e:
        oham.simulate(paper, **kwargs)
    assert e.value.field == field


@pytest.mark.parametrize("kwargs,field", [
    (dict(refine=0.0), "refine"),
    (dict(refine=math.inf), "refine"),
    (dict(refine=1e-8, breakpoints=[0.0, 1.0]), "refine, breakpoints"),
    (dict(breakpoints=[0.0]), "breakpoints"),
    (dict(breakpoints=[0.0, 0.6, 0.4, 1.0]), "breakpoints"),
    (dict(breakpoints=np.array([0.0, 0.5, 0.9])), "breakpoints"),   # must end at t_end
    (dict(starts=0), "starts"),
    (dict(starts=5000), "starts"),
    (dict(criterion="minimax"), "criterion"),
    (dict(method="newton"), "method"),
    (dict(ansatz="taylor"), "ansatz"),
    (dict(ansatz={"degree": 99, "rates": [1.0], "harmonics": [1]}), "ansatz.degree"),
    (dict(ansatz={"degree": 1, "rates": [-1.0], "harmonics": [1]}), "ansatz.rates"),
    (dict(ansatz={"degree": 1, "rates": [1], "harmonics": [99]}), "ansatz.harmonics"),
    (dict(ansatz={"law": {"degree": 1, "terms": 0}}), "ansatz.law.terms"),
    (dict(ansatz={"degree": 1}), "ansatz"),                         # missing keys
    (dict(ansatz=object()), "ansatz"),
    (dict(warm_accept=-1.0), "warm_accept"),
    (dict(breakpoints=[0.0, 1.0], warm_accept=1.0), "warm_accept"),
    (dict(max_pieces=0), "max_pieces"),
    (dict(screen={"iterations": 0, "keep": 8}), "screen.iterations"),
    (dict(screen={"iterations": 10, "keep": 0}), "screen.keep"),
])
def test_fit_rules(paper, kwargs, field):
    with pytest.raises(oham.InputError) as e:
        oham.fit(paper, 1.0, **kwargs)
    assert isinstance(e.value, ValueError)
    assert e.value.field == field, str(e.value)


def test_wrong_types_are_type_errors(paper):
    with pytest.raises(TypeError):
        oham.Model(**{**PAPER, "mu": "twenty"})
    with pytest.raises(TypeError):
        oham.simulate(paper, 1.0, dt="small")
