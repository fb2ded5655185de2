"""The package's surface: the stubs name what the module has, the docstrings carry the math."""

import ast
import inspect
import pathlib

import oham

STUB = pathlib.Path(oham.__file__).with_name("_oham.pyi")


def stub_names():
    tree = ast.parse(STUB.read_text())
    classes = {n.name: {m.name for m in n.body if isinstance(m, ast.FunctionDef)}
               for n in tree.body if isinstance(n, ast.ClassDef)}
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    return classes, functions


def test_the_stubs_name_what_the_module_has():
    classes, functions = stub_names()
    public = {n for n in oham.__all__ if n != "__version__"}
    assert set(classes) | functions == public
    for cls, methods in classes.items():
        for m in methods - {"__init__", "__eq__"}:
            assert hasattr(getattr(oham, cls), m), f"{cls}.{m}"
        members = {n for n, _ in inspect.getmembers(getattr(oham, cls)) if not n.startswith("_")}
        assert members - {"args", "with_traceback", "add_note"} <= methods, cls


def test_docstrings_carry_the_math():
    assert "eq. (29)" in oham.Model.__doc__ and "sgn" in oham.Model.__doc__
    assert "eq. (10)" in oham.Model.from_dimensional.__doc__
    assert "Filippov" in oham.simulate.__doc__
    assert "J = ∫ R² dt" in oham.fit.__doc__
    assert "eq. (41)" in oham.Fit.to_latex.__doc__
    assert "Floquet" in oham.response.__doc__ and "P(s) − s" in oham.response.__doc__
    assert "F\\cos(\\Omega t + \\varphi)" in oham.Harmonic.__doc__
    assert "Savitzky–Golay" in oham.Measurement.__doc__
    assert "eq. (4)" in oham.identify.__doc__ and "BIC" in oham.identify.__doc__
    assert "ValueError" in repr(oham.InputError.__mro__)
    assert issubclass(oham.ComputationError, RuntimeError)
    assert oham.__version__
    assert inspect.signature(oham.simulate).parameters["dt"].default == 0.25


def test_a_screened_fit_says_what_it_pruned(paper):
    """``screen`` is the ``[fit]`` table's: the report carries it, and each piece the starts it
    pruned (the CLI's JSON keys)."""
    f = oham.fit(paper, 3.5, breakpoints=[0.0, 3.5], ansatz="eq40", starts=16,
                 screen={"iterations": 10, "keep": 4}).to_dict()
    assert f["settings"]["screen"] == {"iterations": 10, "keep": 4}
    (piece,) = f["segments"]
    assert 0 < piece["pruned"] <= 12
    plain = oham.fit(paper, 3.5, breakpoints=[0.0, 3.5], ansatz="eq40", starts=16).to_dict()
    assert "screen" not in plain["settings"] and "pruned" not in plain["segments"][0]
