"""oham.identify on arrays (oham.Measurement): the report of the same data read from the rig
files, bit for bit; bad arrays raise InputError naming the array (and the sample)."""

import math
import pathlib
import re

import numpy as np
import pytest

import oham
from conftest import REPO

EXAMPLES = REPO / "crates" / "oham-identify" / "examples"
RIG = EXAMPLES / "rig.toml"
# rig.toml's [data]: columns t, x, v, F; units s, mm, mm/s, N; skip_cycles = 1; conditions from
# the file name.
UNITS = {"t": "s", "x": "mm", "v": "mm/s", "F": "N"}
NAME = re.compile(r"(?P<amplitude>[0-9x]+)mm(?P<frequency>[0-9x]+)Hz(?P<current>[0-9x]+)A")


def read_columns(path: pathlib.Path) -> np.ndarray:
    """A rig file's numbers as the library reads them: '#' comments, commas or blanks, a header."""
    rows = []
    for line in path.read_text().splitlines():
        line = line.split("#")[0].strip()
        if not line:
            continue
        fields = [f.strip() for f in line.split(",")] if "," in line else line.split()
        try:
            rows.append([float(f) for f in fields])
        except ValueError:
            assert not rows, f"{path}: a non-number after the header"
    return np.array(rows)


def conditions(path: pathlib.Path) -> dict:
    m = NAME.search(path.name)
    return {k: float(v.replace("x", ".")) for k, v in m.groupdict().items()}


def measurement(file: str, with_v: bool = True) -> oham.Measurement:
    p = pathlib.Path(file)
    t, x, v, F = read_columns(p).T
    units = UNITS if with_v else {k: u for k, u in UNITS.items() if k != "v"}
    return oham.Measurement(t, x, F, v if with_v else None, units=units, skip_cycles=1,
                            name=file, **conditions(p))


@pytest.fixture(scope="module")
def rig_bingham() -> oham.IdentifyReport:
    return oham.identify(RIG, laws="bingham")


def test_arrays_give_the_file_report_bit_for_bit(rig_bingham):
    files = [f["file"] for f in rig_bingham.files]
    assert len(files) >= 4
    report = oham.identify(measurements=[measurement(f) for f in files], laws="bingham")
    # The whole report: every parameter, standard error, score, note and condition.
    assert report.to_dict() == rig_bingham.to_dict()
    assert report.markdown == rig_bingham.markdown


def test_eq4_across_the_arrays_equals_the_file(tmp_path):
    # rig.toml asks eq. (4) of bingham-body's fc and c0 across the currents.
    law = "bingham-body"
    from_file = oham.identify(RIG, laws=law)
    assert from_file.field, "the config's [identify] field is kept with its law"
    files = [f["file"] for f in from_file.files]
    report = oham.identify(measurements=[measurement(f) for f in files], laws=[law],
                           field={"law": law, "parameters": ["fc", "c0"]})
    assert report.to_dict() == from_file.to_dict()


def test_a_derived_velocity_equals_the_file_without_its_v_column(rig_bingham):
    file = pathlib.Path(rig_bingham.files[0]["file"])
    text = (f'[data]\nfiles = ["{file.name}"]\ncolumns = ["t", "x", "_", "F"]\n'
            'units = { t = "s", x = "mm", F = "N" }\nskip_cycles = 1\n'
            'conditions = { from_name = "(?P<amplitude>[0-9x]+)mm(?P<frequency>[0-9x]+)Hz'
            '(?P<current>[0-9x]+)A", decimal = "x" }\n')
    from_file = oham.identify(toml=text, base_dir=file.parent, laws="bingham").to_dict()
    m = measurement(str(file), with_v=False)
    arrays = oham.identify(measurements=[m], laws="bingham").to_dict()
    arrays["files"][0]["file"] = from_file["files"][0]["file"]
    assert arrays == from_file
    assert any("velocity derived" in n for n in arrays["files"][0]["notes"])


def test_the_measurement_object():
    t, x, F, v = good()
    m = oham.Measurement(t, x, F, frequency=1.0, current=0.5)
    assert m.name is None and len(m) == 401 and m.v is None
    assert m.t.tobytes() == t.tobytes() and m.F.tobytes() == F.tobytes()
    assert m.conditions == {"current": 0.5, "frequency": 1.0}
    assert m.units == {"t": "s", "x": "m", "v": "m/s", "F": "N"}
    assert repr(m) == "Measurement(<401 samples of t, x, F>, current=0.5, frequency=1.0)"
    # Lists and integer arrays are taken as float arrays.
    oham.Measurement(list(t), x.tolist(), F.tolist(), frequency=1)
    report = oham.identify(measurements=[m, oham.Measurement(t, x, F, v, name="B")],
                           laws="bingham")
    assert [f["file"] for f in report.files] == ["measurement 1", "B"]
    # The law's own force F = c0 v + fc sgn(v), exact samples with v measured: the linear
    # least squares recovers c0 to rounding (a 3-column, well-conditioned problem: ~1e3 eps).
    c0 = report.files[1]["fits"][0]["parameters"]["c0"]["value"]
    assert abs(c0 - 100.0) <= 1e-10 * 100.0, report.files[1]["fits"][0]["parameters"]


def good(n=401):
    t = np.linspace(0.0, 2.0, n)
    x = 0.01 * np.sin(2 * np.pi * t)
    v = 0.02 * np.pi * np.cos(2 * np.pi * t)
    return t, x, 100.0 * v + 5.0 * np.sign(v), v


def with_nan(a, i):
    a = a.copy()
    a[i] = math.nan
    return a


@pytest.mark.parametrize("change,field,index", [
    (lambda t, x, F, v: (t, with_nan(x, 7), F, v), "x", 7),
    (lambda t, x, F, v: (t, x, with_nan(F, 0), v), "F", 0),
    (lambda t, x, F, v: (with_nan(t, 400), x, F, v), "t", 400),
    (lambda t, x, F, v: (t, x, F, np.where(np.arange(401) == 3, math.inf, v)), "v", 3),
    (lambda t, x, F, v: (np.where(np.arange(401) == 9, t[8], t), x, F, v), "t", 9),   # repeated
    (lambda t, x, F, v: (t[::-1].copy(), x, F, v), "t", 1),                          # decreasing
    (lambda t, x, F, v: (t, x, F[:-1], v), "F", None),                               # length
    (lambda t, x, F, v: (t, x[:-2], F, v), "x", None),
    (lambda t, x, F, v: (t, x, F, v[:5]), "v", None),
    (lambda t, x, F, v: (t[:150], x[:150], F[:150], v[:150]), "t", None),          # < 1 cycle
])
def test_bad_arrays(change, field, index):
    t, x, F, v = change(*good())
    with pytest.raises(oham.InputError) as e:
        oham.Measurement(t, x, F, v, frequency=1.0, name="rig A")
    assert isinstance(e.value, ValueError)
    assert e.value.field == field, str(e.value)
    assert e.value.index == index, str(e.value)
    assert str(e.value).startswith("rig A: ")


@pytest.mark.parametrize("kwargs,field", [
    (dict(units={"x": "inch"}), "units.x"),
    (dict(units={"y": "m"}), "units.y"),
    (dict(skip_cycles=-1.0), "skip_cycles"),
    (dict(skip=math.nan), "skip"),
    (dict(skip_cycles=1.0, skip=0.5), "skip_cycles"),
    (dict(half_width=0), "half_width"),
    (dict(sign="median"), "sign"),
    (dict(frequency=-1.0), "frequency"),
    (dict(current=math.inf), "current"),
    (dict(skip_cycles=1.5), "t"),                          # 2 s at 1 Hz: < 1 cycle left
])
def test_bad_settings(kwargs, field):
    t, x, F, v = good()
    kwargs = {"frequency": 1.0, **kwargs}
    with pytest.raises(oham.InputError) as e:
        oham.Measurement(t, x, F, v, **kwargs)
    assert e.value.field == field, str(e.value)


def test_the_sign_rule_is_the_callers():
    """``sign="sgn"`` regresses on sgn v itself; the default on its expectation given the
    velocity's noise: the notes say which, and the fits differ where v is noisy."""
    t, x, F, v = good(4001)
    rng = np.random.default_rng(1)
    noisy = v + 2e-3 * rng.standard_normal(v.shape)
    reports = {
        rule: oham.identify(measurements=[oham.Measurement(t, x, F, noisy, frequency=1.0,
                                                           **kw)], laws="bingham")
        for rule, kw in [("expected", {}), ("sgn", dict(sign="sgn"))]
    }
    notes = {r: " ".join(rep.files[0]["notes"]) for r, rep in reports.items()}
    assert "expectation erf" in notes["expected"]
    assert "expectation erf" not in notes["sgn"] and "wrong sgn v" in notes["sgn"]
    fc = {r: rep.files[0]["fits"][0]["parameters"]["fc"]["value"] for r, rep in reports.items()}
    assert fc["expected"] != fc["sgn"]


def test_the_states_path_is_the_callers():
    """``smooth_x=False`` integrates the internal states along x as given; the default along x
    smoothed where its noise is resolved: the notes say which, and the fits differ where x is
    noisy."""
    t, x, F, v = good(4001)
    rng = np.random.default_rng(2)
    noisy = x + 5e-6 * rng.standard_normal(x.shape)
    reports = {
        key: oham.identify(measurements=[oham.Measurement(t, noisy, F, v, frequency=1.0,
                                                          **kw)], laws="bingham-body")
        for key, kw in [("smoothed", {}), ("raw", dict(smooth_x=False))]
    }
    notes = {k: " ".join(rep.files[0]["notes"]) for k, rep in reports.items()}
    assert "x smoothed for the internal states" in notes["smoothed"]
    assert "x smoothed" not in notes["raw"]
    k = {key: rep.files[0]["fits"][0]["parameters"]["k"]["value"] for key, rep in reports.items()}
    assert k["smoothed"] != k["raw"]


def test_no_frequency_to_estimate():
    t = np.linspace(0.0, 1.0, 200)
    with pytest.raises(oham.InputError) as e:
        oham.Measurement(t, t, t, t)                # x rises once: no cycle to estimate from
    assert e.value.field == "frequency"


def test_bad_identify_arguments():
    t, x, F, v = good()
    m = oham.Measurement(t, x, F, v, frequency=1.0)
    short = oham.Measurement(t[::8], x[::8], F[::8], v[::8], frequency=1.0)   # 51 samples
    with pytest.raises(oham.InputError) as e:                # 20 samples per parameter
        oham.identify(measurements=[short], laws="herschel-bulkley")
    assert e.value.field == "t" and "20" in e.value.rule
    for kwargs, field in [
        (dict(measurements=[]), "measurements"),
        (dict(measurements=[m], laws="maxwell"), "laws"),
        (dict(measurements=[m], laws=[]), "laws"),
        (dict(measurements=[m], field={"law": "bingham", "parameters": ["zz"]}),
         "field.parameters"),
        (dict(measurements=[m], field={"law": "nope", "parameters": []}), "field.law"),
        (dict(measurements=[m], field={"law": "bingham"}), "field.parameters"),
        (dict(measurements=[m], toml="[data]"), "path"),
        (dict(path=RIG, field={"law": "bingham", "parameters": []}), "field"),
    ]:
        with pytest.raises(oham.InputError) as e:
            oham.identify(**kwargs)
        assert e.value.field == field, (kwargs, str(e.value))
    with pytest.raises(TypeError):
        oham.identify(measurements=[(t, x, F)])


def test_threads_give_the_sequential_reports(rig_bingham):
    from concurrent.futures import ThreadPoolExecutor

    files = [f["file"] for f in rig_bingham.files]

    def one(file):
        return oham.identify(measurements=[measurement(file)], laws="bingham").to_dict()

    sequential = [one(f) for f in files]
    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(one, files))
    assert parallel == sequential
    assert len({r["files"][0]["best"] + repr(r["files"][0]["fits"]) for r in sequential}) == len(files)
