"""oham.identify against the CLI's JSON, bit for bit: the free-decay example and a rig config."""

import json
import pathlib
import subprocess

import pytest

import oham
from conftest import REPO, find_cli

DECAY = REPO / "crates" / "oham-identify" / "examples" / "decay.toml"


def cli_report(config: pathlib.Path, tmp_path: pathlib.Path, *flags: str) -> dict:
    out = tmp_path / "report.json"
    r = subprocess.run(
        [str(find_cli()), "identify", str(config), "--out", str(out), *flags],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    return json.loads(out.read_text())


def test_free_decay_equals_the_cli(tmp_path):
    report = oham.identify(DECAY)
    assert report.to_dict() == cli_report(DECAY, tmp_path)
    assert report.best == ["free-decay"]
    fit = report.files[0]["fits"][0]
    assert fit["converged"] is True
    assert set(fit["parameters"]) == {"c", "mu", "alpha", "beta", "f0", "A", "v0", "omega_n"}
    assert "free-decay" in repr(report) and "free-decay" in report.markdown


def test_a_toml_string_with_a_base_directory(tmp_path):
    text = DECAY.read_text()
    report = oham.identify(toml=text, base_dir=DECAY.parent)
    assert report.to_dict()["files"] == cli_report(DECAY, tmp_path)["files"]


def test_a_rig_config_with_one_law_equals_the_cli(tmp_path):
    rig = REPO / "crates" / "oham-identify" / "examples" / "rig.toml"
    report = oham.identify(rig, laws="bingham")
    assert report.to_dict() == cli_report(rig, tmp_path, "--law", "bingham")


def test_bad_input_is_an_input_error_naming_the_field():
    bad = '[free_decay]\nfiles = ["decay/*.csv"]\ncolumns = ["t", "x", "F"]\n'
    with pytest.raises(oham.InputError) as e:
        oham.identify(toml=bad, base_dir=DECAY.parent)
    assert e.value.field == "free_decay.columns" and e.value.value == "F"
    assert isinstance(e.value, ValueError)
    with pytest.raises(oham.InputError) as e:
        oham.identify(DECAY, laws="bingham")
    assert e.value.field == "laws"
    with pytest.raises(oham.InputError):
        oham.identify()
    with pytest.raises(oham.InputError):
        oham.identify(REPO / "no-such-config.toml")


def test_threads_give_the_sequential_reports():
    from concurrent.futures import ThreadPoolExecutor

    sequential = [oham.identify(DECAY).to_dict() for _ in range(2)]
    with ThreadPoolExecutor(max_workers=2) as pool:
        parallel = [r.to_dict() for r in pool.map(lambda _: oham.identify(DECAY), range(2))]
    assert parallel == sequential
