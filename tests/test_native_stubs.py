"""The committed type stub ``rik_pin/_native.pyi`` describes the compiled extension.

mypy checks the Python side against the stub, so a stub that drifts from the binding hides
real errors: every name, every class member and every function's parameters (names, order,
which have defaults) must be the module's, read from nanobind's own signatures.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import rik_pin._native as native

STUB = Path(__file__).resolve().parents[1] / "rik_pin" / "_native.pyi"


def _stub() -> ast.Module:
    return ast.parse(STUB.read_text())


def _split_top_level(text: str) -> list[str]:
    """``text`` split at the commas outside brackets and quotes."""
    parts, depth, quote, current = [], 0, "", ""
    for char in text:
        if quote:
            quote = "" if char == quote else quote
        elif char in "'\"":
            quote = char
        elif char in "([{":
            depth += 1
        elif char in ")]}":
            depth -= 1
        elif char == "," and depth == 0:
            parts.append(current)
            current = ""
            continue
        current += char
    if current.strip():
        parts.append(current)
    return [p.strip() for p in parts]


def _runtime_parameters(function: object) -> list[tuple[str, bool]]:
    """(name, has a default) of each parameter, from nanobind's ``__nb_signature__``."""
    signature = function.__nb_signature__[0][0]  # type: ignore[attr-defined]
    inside = signature[signature.index("(") + 1 : signature.rindex(") ->")]
    out = []
    for part in _split_top_level(inside):
        name = part.split(":", 1)[0].split("=", 1)[0].strip()
        if name not in ("self", "*", "/"):
            out.append((name, _has_default(part)))
    return out


def _has_default(parameter: str) -> bool:
    """Whether ``name: type = value`` has its ``=`` outside the type's brackets."""
    depth = 0
    for char in parameter:
        depth += char in "([{"
        depth -= char in ")]}"
        if char == "=" and depth == 0:
            return True
    return False


def _stub_parameters(node: ast.FunctionDef) -> list[tuple[str, bool]]:
    positional = node.args.args
    defaults = [False] * (len(positional) - len(node.args.defaults)) + [True] * len(
        node.args.defaults
    )
    return [(a.arg, d) for a, d in zip(positional, defaults, strict=True) if a.arg != "self"]


def _public(names: object) -> set[str]:
    return {n for n in names if not n.startswith("_")}  # type: ignore[attr-defined]


def test_the_stub_names_exactly_the_module_s_public_names():
    stub = set()
    for node in _stub().body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef):
            stub.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            stub.add(node.target.id)
    assert stub == _public(dir(native))


FUNCTIONS = [n.name for n in _stub().body if isinstance(n, ast.FunctionDef)]
CLASSES = [n for n in _stub().body if isinstance(n, ast.ClassDef)]


@pytest.mark.parametrize("name", FUNCTIONS)
def test_each_function_s_parameters_are_the_binding_s(name):
    node = next(n for n in _stub().body if isinstance(n, ast.FunctionDef) and n.name == name)
    assert _stub_parameters(node) == _runtime_parameters(getattr(native, name))


@pytest.mark.parametrize("node", CLASSES, ids=[c.name for c in CLASSES])
def test_each_class_s_members_and_methods_are_the_binding_s(node):
    cls = getattr(native, node.name)
    members = set()
    for item in node.body:
        if isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
            members.add(item.target.id)
        elif isinstance(item, ast.FunctionDef) and not item.name.startswith("_"):
            members.add(item.name)
            runtime = getattr(cls, item.name)
            assert _stub_parameters(item) == _runtime_parameters(runtime), item.name
    assert members == _public(vars(cls))
