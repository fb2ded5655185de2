"""oham.response against the CLI's JSON, bit for bit; Harmonic's rules; threads."""

import json
import math
import pathlib
import subprocess
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import oham
from conftest import REPO, find_cli

EXAMPLES = REPO / "crates" / "oham" / "examples"
STICK_SLIP = EXAMPLES / "forced_stick_slip.toml"
# forced_stick_slip.toml's [model] and [forcing], as keywords.
VALUES = dict(c=0.1, mu=2.0, alpha=0.0, beta=0.3, f0=0.0, A=0.0, v0=0.0)
OMEGA = (0.4, 1.6, 6)


def cli_response(config: pathlib.Path, omega: str, tmp_path: pathlib.Path, *extra: str) -> dict:
    out = tmp_path / "r.json"
    r = subprocess.run(
        [str(find_cli()), "response", str(config), "--omega", omega, "--quiet", "--out", str(out),
         *extra],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def curve_cli(tmp_path_factory) -> dict:
    return cli_response(STICK_SLIP, "0.4:1.6:6", tmp_path_factory.mktemp("response"))


@pytest.fixture(scope="module")
def curve() -> oham.Response:
    return oham.response(oham.Model.from_toml(STICK_SLIP), omega=OMEGA)


def test_the_file_model_equals_the_cli(curve, curve_cli):
    assert curve.to_dict() == curve_cli
    points = curve_cli["points"]
    assert len(curve) == len(points) >= OMEGA[2]
    for key in ("omega", "amplitude", "phase", "stuck_fraction", "peak_force"):
        got = getattr(curve, key)
        assert got.dtype == np.float64 and got.shape == (len(points),)
        # Bit for bit: the same doubles, not close ones.
        assert got.tobytes() == np.array([p[key] for p in points]).tobytes(), key
    for key in ("periodic", "stable", "turning_point"):
        assert getattr(curve, key).dtype == np.bool_
        assert getattr(curve, key).tolist() == [p[key] for p in points], key
    assert curve.branch.tolist() == [p["branch"] for p in points]
    assert curve.multipliers.shape == (len(points), 3)
    want = np.array([[complex(re, im) for re, im in p["multipliers"]] for p in points])
    assert curve.multipliers.tobytes() == want.tobytes()
    assert curve.notes == [p["note"] for p in points]
    assert curve.monodromy == [p["monodromy"] for p in points]
    # Through stick and slip every matrix comes from the variational equations.
    assert set(curve.monodromy) == {"variational"}
    assert {p["monodromy_note"] for p in points} == {None}
    assert curve.complete is curve_cli["complete"]
    assert set(curve_cli["points"][0]) == {
        "omega", "amplitude", "phase", "stuck_fraction", "peak_force", "periodic", "stable",
        "multipliers", "monodromy", "monodromy_note", "oham_error", "oham_error_estimate",
        "oham_periodicity", "branch", "turning_point", "note",
    }
    assert repr(curve).startswith(f"Response(omega=array(<{len(points)} points on [0.4, ")


def test_a_curve_through_folds_equals_the_cli(tmp_path):
    # The hardening cubic folds twice: the unstable middle branch between two turning points.
    cubic = EXAMPLES / "forced_stiff_cubic.toml"
    r = oham.response(oham.Model.from_toml(cubic), omega=(0.6, 3.6, 40))
    assert r.to_dict() == cli_response(cubic, "0.6:3.6:40", tmp_path)
    assert r.turning_point.sum() == 2 and set(r.branch.tolist()) == {0, 1, 2}
    assert not r.stable[r.branch == 1].any() and r.stable[r.branch != 1].all()
    # omega turns back on the middle branch.
    assert np.any(np.diff(r.omega[r.branch == 1]) < 0)


def test_keywords_and_a_harmonic_equal_the_file(curve):
    forcing = oham.Harmonic(amplitude=0.4, frequency=0.6, phase=0.0)
    assert oham.response(oham.Model(**VALUES), forcing, omega=OMEGA).to_dict() == curve.to_dict()
    assert forcing.to_dict() == {"kind": "harmonic", "amplitude": 0.4, "frequency": 0.6,
                                 "phase": 0.0}
    assert repr(forcing) == "Harmonic(amplitude=0.4, frequency=0.6, phase=0.0)"


def test_one_frequency_is_the_cli_point(tmp_path):
    model = oham.Model.from_toml(STICK_SLIP)
    one = oham.response(model)                 # omega=None: the forcing's own frequency, 0.6
    assert one.to_dict() == cli_response(STICK_SLIP, "0.6:0.6:1", tmp_path)
    assert one.omega.tolist() == [0.6]
    # A periodic stable stick-slip state: every multiplier inside the unit circle, some time stuck.
    assert one.periodic[0] and one.stable[0]
    assert np.all(np.abs(one.multipliers[0]) < 1.0)
    assert 0.0 < one.stuck_fraction[0] < 1.0
    assert 0.0 <= one.phase[0] < 2.0 * math.pi


@pytest.mark.parametrize("args,field", [
    (dict(amplitude=math.nan, frequency=1.0), "amplitude"),
    (dict(amplitude=math.inf, frequency=1.0), "amplitude"),
    (dict(amplitude=1.0, frequency=0.0), "frequency"),
    (dict(amplitude=1.0, frequency=-2.0), "frequency"),
    (dict(amplitude=1.0, frequency=1.0, phase=math.nan), "phase"),
])
def test_harmonic_rules(args, field):
    with pytest.raises(oham.InputError) as e:
        oham.Harmonic(**args)
    assert isinstance(e.value, ValueError)
    assert e.value.field == field, str(e.value)


@pytest.mark.parametrize("omega", [(-0.5, 1.0, 5), (0.5, math.inf, 5), (0.5, 1.0, 0),
                                   (0.5, 1.0, -3), (0.0, 1.0, 5)])
def test_bad_omega(omega):
    with pytest.raises(oham.InputError) as e:
        oham.response(oham.Model(**VALUES), oham.Harmonic(0.4, 0.6), omega=omega)
    assert e.value.field == "omega", str(e.value)
    with pytest.raises(oham.InputError) as e:             # a file's model: the same keyword
        oham.response(oham.Model.from_toml(STICK_SLIP), omega=omega)
    assert e.value.field == "omega", str(e.value)


def test_a_forcing_is_needed_and_must_be_harmonic():
    with pytest.raises(oham.InputError) as e:
        oham.response(oham.Model(**VALUES), omega=OMEGA)
    assert e.value.field == "forcing"
    with pytest.raises(oham.InputError) as e:
        oham.response(oham.Model.from_toml(EXAMPLES / "forced_ground_record.toml"), omega=OMEGA)
    assert e.value.field == "forcing.kind"
    with pytest.raises(TypeError):
        oham.response(oham.Model(**VALUES), {"amplitude": 0.4}, omega=OMEGA)


def one_point(amplitude):
    forcing = oham.Harmonic(amplitude, 0.8)
    return oham.response(oham.Model(**VALUES), forcing, omega=(0.8, 0.8, 1)).to_dict()


def test_thread_parallel_equals_sequential():
    amplitudes = [0.35, 0.4, 0.5, 0.6]
    sequential = [one_point(a) for a in amplitudes]
    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(one_point, amplitudes))
    assert parallel == sequential
    # Different forcings, different steady states: the comparison can fail.
    assert len({json.dumps(r) for r in sequential}) == len(amplitudes)


def test_oham_along_a_curve_equals_the_cli(tmp_path):
    # oham=True fits OHAM over the steady period at every point, as `oham response --oham`;
    # every point through stick and slip within the 1e-4 of the shooting solution.
    stick = EXAMPLES / "forced_stick_slip.toml"
    r = oham.response(oham.Model.from_toml(stick), omega=(0.5, 0.9, 2), oham=True)
    assert r.to_dict() == cli_response(stick, "0.5:0.9:2", tmp_path, "--oham")
    assert np.all(r.oham_error <= 1e-4) and np.all(r.oham_periodicity <= 1e-4)
    plain = oham.response(oham.Model.from_toml(stick), omega=(0.5, 0.9, 2))
    assert np.isnan(plain.oham_error).all()
    assert plain.amplitude.tobytes() == r.amplitude.tobytes()
