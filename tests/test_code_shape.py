"""The shape the code keeps: files about one thing, short functions, small signatures,
no paper-specific branches outside ``paper/``, two code paths (no raw LAPACK in Python),
a short README, and no test that compares floats bit for bit."""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "extjac"
#: The limits: lines of a module, lines of a function body (its docstring excluded),
#: parameters of a public function or method (self and cls excluded), lines of the README.
MAX_MODULE_LINES = 450
MAX_BODY_LINES = 60
MAX_PARAMETERS = 8
MAX_README_LINES = 200


def _sources() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def _body_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    body = node.body
    if isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value,
                                                                                                 str):
        body = body[1:]
    if not body:
        return 0
    return int(body[-1].end_lineno or body[-1].lineno) - body[0].lineno + 1


def _parameters(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = node.args
    names = [p.arg for p in (*a.posonlyargs, *a.args, *a.kwonlyargs) if p.arg not in ("self", "cls")]
    return len(names) + (a.vararg is not None) + (a.kwarg is not None)


def _functions(tree: ast.AST, public: bool, prefix: str = "") -> Iterator[tuple[str, bool, ast.FunctionDef]]:
    """Every function and method with its dotted name and whether it is public (its own
    name and every enclosing class's name without a leading underscore; nested
    functions are private)."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            name = node.name
            yield prefix + name, public and (not name.startswith("_") or name == "__init__"), node  # type: ignore[misc]
            yield from _functions(node, False, prefix + name + ".")
        elif isinstance(node, ast.ClassDef):
            yield from _functions(node, public and not node.name.startswith("_"), prefix + node.name + ".")


def _public_module(path: Path) -> bool:
    return not any(part.startswith("_") and part != "__init__.py" for part in path.relative_to(PACKAGE).parts)


def _everything() -> Iterator[tuple[Path, str, bool, ast.FunctionDef]]:
    for path in _sources():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for name, public, node in _functions(tree, _public_module(path)):
            yield path, name, public, node


def test_every_module_is_at_most_450_lines():
    long = {p.relative_to(ROOT).as_posix(): n for p in _sources()
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES}
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"


def test_every_function_body_is_at_most_60_lines():
    long = {f"{p.relative_to(ROOT).as_posix()}:{name}": n for p, name, _, node in _everything()
            if (n := _body_lines(node)) > MAX_BODY_LINES}
    assert not long, f"function bodies over {MAX_BODY_LINES} lines: {long}"


def test_no_public_function_takes_more_than_8_parameters():
    wide = {f"{p.relative_to(ROOT).as_posix()}:{name}": n for p, name, public, node in _everything()
            if public and (n := _parameters(node)) > MAX_PARAMETERS}
    assert not wide, f"public functions with more than {MAX_PARAMETERS} parameters: {wide}"


def test_the_measures_see_what_they_measure():
    """The counters on a made-up function: 9 parameters, a 2-line body under a docstring."""
    tree = ast.parse("class A:\n    def f(self, a, b, *c, d, e, f, g, i, **h):\n        '''doc'''\n        x = 1\n"
                     "        return x\n    def _g(self, a, b, c, d, e, f, g, h, i): pass\n")
    (name, public, node), (name_g, public_g, _) = list(_functions(tree, True))
    assert (name, public, _parameters(node), _body_lines(node)) == ("A.f", True, 9, 2)
    assert (name_g, public_g) == ("A._g", False)


def test_the_paper_is_asked_about_only_under_paper():
    """Generic code asks the registries, never whether this is the paper's robot."""
    asking = [p.relative_to(ROOT).as_posix() for p in _sources()
              if "paper" not in p.relative_to(PACKAGE).parts and re.search(r"\bis_paper", p.read_text("utf-8"))]
    assert not asking


def test_no_raw_lapack_in_python():
    """Two paths: the batched numpy reference and the compiled core, no third on LAPACK."""
    raw = [p.relative_to(ROOT).as_posix() for p in _sources()
           if re.search(r"\blapack\b|get_lapack_funcs", p.read_text("utf-8"))]
    assert not raw


def test_the_readme_is_read_in_five_minutes():
    assert len((ROOT / "README.md").read_text(encoding="utf-8").splitlines()) <= MAX_README_LINES


#: What compares floats bit for bit: their hexadecimal or byte images. numpy picks SIMD
#: kernels per CPU, so such a comparison fails on another machine; tests use tolerances.
BIT_FOR_BIT = re.compile(r"\.hex\(\)|float\.fromhex|\.tobytes\(\)\s*==|==\s*\S+\.tobytes\(\)")


@pytest.mark.parametrize("line,found", [
    ("assert [float(v).hex() for v in x] == expected", True),
    ("assert a.tobytes() == b.tobytes()", True),
    ("y = float.fromhex(s)", True),
    ("np.testing.assert_allclose(a, b, rtol=1e-12)", False),
])
def test_the_bit_for_bit_pattern(line, found):
    assert bool(BIT_FOR_BIT.search(line)) is found


def test_no_test_compares_floats_bit_for_bit():
    here = Path(__file__).name
    hits = [f"{p.name}:{i}" for p in sorted((ROOT / "tests").glob("*.py")) if p.name != here
            for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1) if BIT_FOR_BIT.search(line)]
    assert not hits, f"bit-for-bit float comparisons: {hits}"
