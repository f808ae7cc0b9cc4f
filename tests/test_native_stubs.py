"""The committed type stub ``rik_pin/_native.pyi`` describes the compiled extension.

mypy checks the Python side against the stub, so a stub that drifts from the binding hides
real errors. The stub is nanobind's own (``python -m nanobind.stubgen -m rik_pin._native -o
rik_pin/_native.pyi``): the test generates it again from the built module and compares, and
checks that every native result is typed field by field (no ``Any``, no bare tuples).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import rik_pin._native as native

STUB = Path(__file__).resolve().parents[1] / "rik_pin" / "_native.pyi"


def test_the_committed_stub_is_the_one_nanobind_generates(tmp_path):
    out = tmp_path / "_native.pyi"
    command = [
        sys.executable,
        "-m",
        "nanobind.stubgen",
        "-q",
        "-m",
        "rik_pin._native",
        "-o",
        str(out),
    ]
    subprocess.run(command, check=True, capture_output=True, text=True, timeout=120)
    assert out.read_text() == STUB.read_text(), (
        "rik_pin/_native.pyi is stale; regenerate it with: python -m nanobind.stubgen -m "
        "rik_pin._native -o rik_pin/_native.pyi"
    )


def test_the_stub_names_exactly_the_module_s_public_names():
    stub = set()
    for node in ast.parse(STUB.read_text()).body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef):
            stub.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            stub.add(node.target.id)
    assert stub == {n for n in dir(native) if not n.startswith("_")}


def test_no_result_crosses_untyped():
    tree = ast.parse(STUB.read_text())
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    assert "Any" not in names
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef) and node.returns is not None:
            returned = ast.unparse(node.returns)
            assert not returned.startswith("tuple"), f"{node.name} returns a positional {returned}"
