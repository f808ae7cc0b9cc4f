"""The job layer's structure, read from its source with ``ast``: no function is over 60 lines
(``run_job`` is its stages, each a function of its own)."""

import ast
from pathlib import Path

import rik_pin.job

JOB = Path(rik_pin.job.__file__).resolve().parent

#: The most lines a function (decorators and docstring included) may span.
MAX_LINES = 60


def long_functions(source: str, limit: int = MAX_LINES) -> list[tuple[str, int]]:
    """(name, lines) of every function or method in ``source`` that spans more than ``limit``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            first = min([node.lineno, *(d.lineno for d in node.decorator_list)])
            lines = (node.end_lineno or node.lineno) - first + 1
            if lines > limit:
                found.append((node.name, lines))
    return found


def body(lines: int, indent: str = "    ") -> str:
    return "\n".join(f"{indent}x = {i}" for i in range(lines))


def test_the_check_counts_lines():
    assert long_functions(f"def f():\n{body(59)}\n") == []  # 60 lines with its def
    assert long_functions(f"def f():\n{body(60)}\n") == [("f", 61)]
    method = f"class A:\n    @property\n    def g(self):\n{body(59, '        ')}\n"
    assert long_functions(method) == [("g", 61)]  # its decorator counts
    nested = f"def outer():\n    def inner():\n{body(60, '        ')}\n"
    assert long_functions(nested) == [("outer", 62), ("inner", 61)]


def test_no_function_in_the_job_layer_is_over_60_lines():
    files = sorted(JOB.glob("*.py"))
    assert JOB / "run.py" in files
    found = {
        f"{path.name}:{name}": lines
        for path in files
        for name, lines in long_functions(path.read_text())
    }
    assert not found, f"functions over {MAX_LINES} lines: {found}"
