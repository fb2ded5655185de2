"""Shared fixtures: the paper's case, a sticking case, and the Rust CLI the numbers are compared with."""

import json
import os
import pathlib
import subprocess

import pytest

import oham

REPO = pathlib.Path(__file__).resolve().parents[3]

# The paper's §4 case (eq. (29)–(30)).
PAPER = dict(c=0.1, mu=20.0, alpha=1.0, beta=0.1, f0=0.1, A=5.0, v0=0.1)
# A damper that sticks: a yield force large against the spring force left after a few swings.
STICKING = dict(c=0.1, mu=20.0, alpha=1.0, beta=0.5, f0=0.1, A=2.0, v0=0.0)


def model_toml(values: dict, t_end: float, fit: str = "") -> str:
    """A configuration file for the CLI with these [model] values."""
    lines = ["[model]"]
    for k, v in values.items():
        lines.append(f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"')
    lines += ["[time]", f"t_end = {t_end!r}"]
    if fit:
        lines += ["[fit]", fit]
    return "\n".join(lines) + "\n"


def find_cli() -> pathlib.Path:
    """The `oham` binary: $OHAM_CLI, else the repository's target/{release,debug}/oham."""
    env = os.environ.get("OHAM_CLI")
    candidates = [pathlib.Path(env)] if env else [
        REPO / "target" / "release" / "oham",
        REPO / "target" / "debug" / "oham",
    ]
    for c in candidates:
        if c.is_file():
            return c
    pytest.fail(
        "the Rust CLI `oham` is needed to compare numbers bit for bit: build it "
        "(cargo build --bin oham) or set OHAM_CLI"
    )


class Cli:
    """Runs the Rust CLI on a configuration and returns its JSON."""

    def __init__(self, exe: pathlib.Path, tmp: pathlib.Path):
        self.exe = exe
        self.tmp = tmp
        self.n = 0

    def _config(self, text: str) -> pathlib.Path:
        self.n += 1
        p = self.tmp / f"case{self.n}.toml"
        p.write_text(text)
        return p

    def run(self, *args: str) -> str:
        out = subprocess.run([str(self.exe), *args], capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        return out.stdout

    def simulate(self, config_text: str, *flags: str) -> dict:
        p = self._config(config_text)
        return json.loads(self.run("simulate", str(p), "--format", "json", *flags))

    def fit(self, config_text: str) -> tuple[dict, pathlib.Path]:
        p = self._config(config_text)
        out = p.with_suffix(".json")
        self.run("fit", str(p), "--quiet", "--out", str(out))
        return json.loads(out.read_text()), out


@pytest.fixture(scope="session")
def cli(tmp_path_factory) -> Cli:
    return Cli(find_cli(), tmp_path_factory.mktemp("cli"))


@pytest.fixture(scope="session")
def paper() -> oham.Model:
    return oham.Model(**PAPER)


@pytest.fixture(scope="session")
def sticking() -> oham.Model:
    return oham.Model(**STICKING)


@pytest.fixture(scope="session")
def paper_fit(paper) -> oham.Fit:
    """The paper's case on [0, 10] in refined mode at 1e-9 (the issue's example)."""
    return oham.fit(paper, t_end=10.0, refine=1e-9)


@pytest.fixture(scope="session")
def paper_fit_cli(cli) -> tuple[dict, pathlib.Path]:
    return cli.fit(model_toml(PAPER, 10.0, "refine = 1e-9"))
