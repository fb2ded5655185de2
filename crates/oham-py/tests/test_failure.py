"""A failed computation raises ComputationError with how far it got and the partial result."""

import numpy as np
import pytest

import oham


def test_a_fit_stopped_by_its_budget_carries_the_partial_fit(paper):
    with pytest.raises(oham.ComputationError) as e:
        oham.fit(paper, 10.0, refine=1e-9, max_pieces=3)
    err = e.value
    assert isinstance(err, RuntimeError)
    assert "max_pieces = 3" in str(err)
    f = err.partial
    assert isinstance(f, oham.Fit) and not f.complete and f.error
    assert len(f.pieces) == 3
    assert 0.0 < err.t_reached == f.t_reached == f.pieces[-1].interval[1] < 10.0
    # The partial fit is a fit up to t_reached: evaluable there, and the same pieces a
    # complete fit starts with (the driver is deterministic, left to right).
    assert f.t[-1] == f.t_reached and np.array_equal(f.eval(f.t), f.x)
    with pytest.raises(oham.InputError):
        f.eval(f.t_reached + 0.1)
    with pytest.raises(oham.ComputationError) as e5:
        oham.fit(paper, 10.0, refine=1e-9, max_pieces=5)
    longer = e5.value.partial
    assert [p.to_dict() for p in longer.pieces[:3]] == [p.to_dict() for p in f.pieces]
    assert f.to_dict()["complete"] is False


def test_a_tolerance_the_ansatz_cannot_meet_fails_with_its_reason(paper):
    # eq. (40) has 5 parameters: J/L = 1e-300 is out of its reach on any segment.
    with pytest.raises(oham.ComputationError) as e:
        oham.fit(paper, 1.0, refine=1e-300, ansatz="eq40", starts=1)
    err = e.value
    assert "tolerance not met" in str(err)
    assert err.t_reached is not None and err.t_reached < 1.0
    if err.partial is not None:
        assert err.partial.t_reached == err.t_reached and not err.partial.complete
