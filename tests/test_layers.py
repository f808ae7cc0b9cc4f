"""The package's layering, read from the source with ``ast``, and its public names.

Layers, lowest first: the private base modules (``errors``, then ``_enums``, ``_io``,
``_progress``, ``_values``, ``_version``, which may import ``errors`` only), then ``kinematics``,
``loops``, ``solver``, ``collision``, ``timing``, ``scores``, ``reference``, ``job``,
``study``, ``viz``, ``cli``. A module may import its own layer and the layers below it,
except that ``viz`` may not use ``scores`` or ``study``, and no layer uses ``reference``.

``reference`` is the Python form of what the native core computes (the band, batched Newton,
the scores at stacked configurations), for the tests that compare the two; it sits above
the capabilities it shares (``solver``'s ``Problem``, options, single Newton run and
tracking error; ``scores``' Jacobian formulas) and the library never calls it.
``rik_pin/__init__.py`` (which re-exports every layer but ``reference``) and
``__main__.py`` are exempt.

The import graph between modules has no cycle: none among the imports that run (at module
level or inside functions), and none either once the imports under ``if TYPE_CHECKING:``
count too (a type-only cycle is still two modules that need each other). Only ``reference``
imports toppra, the tests' oracle of the native timing.
"""

import ast
import importlib
from pathlib import Path

import pytest

import rik_pin

PACKAGE = Path(rik_pin.__file__).resolve().parent

BASE = (
    "errors",
    "_enums",
    "_io",
    "_progress",
    "_ranking",
    "_values",
    "_version",
    "_native",
)  # _native: the compiled core
LAYERS = (
    "kinematics",
    "loops",
    "solver",
    "collision",
    "timing",
    "scores",
    "reference",
    "job",
    "study",
    "viz",
    "cli",
)
EXEMPT = ("rik_pin", "rik_pin.__main__")


def allowed(unit: str) -> set[str]:
    """The units (base modules or layers) that ``unit`` may import from."""
    if unit == "errors":
        return {"errors"}
    if unit in BASE:
        return {unit, "errors"}
    below = set(LAYERS[: LAYERS.index(unit) + 1]) | set(BASE)
    if unit == "viz":
        below -= {"scores", "study"}
    if unit != "reference":
        below -= {"reference"}
    return below


def module_name(path: Path) -> str:
    parts = ["rik_pin", *path.relative_to(PACKAGE).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def unit_of(module: str) -> str | None:
    """The base module or layer of a ``rik_pin`` module name; None for the top package."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def imported_modules(path: Path) -> list[tuple[int, str]]:
    """(line, absolute module name) of every rik_pin import in a file of the package."""
    return imports_of(path.read_text(), module_name(path), path.name == "__init__.py")


def imports_of(source: str, module: str, is_package: bool = False) -> list[tuple[int, str]]:
    """(line, absolute module name) of every rik_pin import in ``source``, relative ones resolved.

    ``from .. import x`` counts as importing ``rik_pin.x``; imports inside functions and under
    ``TYPE_CHECKING`` count too.
    """
    package = module if is_package else module.rpartition(".")[0]
    found: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                if node.level > 1:
                    base = base[: -(node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target == "rik_pin":  # from rik_pin import errors / from .. import kinematics
                found += [(node.lineno, f"rik_pin.{alias.name}") for alias in node.names]
            else:
                found.append((node.lineno, target))
    return [(line, name) for line, name in found if name.split(".")[0] == "rik_pin"]


def problems_of(module: str, imports: list[tuple[int, str]]) -> list[str]:
    """What breaks the layering in ``module``'s imports (empty if nothing)."""
    unit = unit_of(module)
    if unit not in BASE + LAYERS:
        return [f"{module} belongs to no layer"]
    problems = []
    for line, target in imports:
        other = unit_of(target)
        if target == "rik_pin" or other not in BASE + LAYERS:
            problems.append(f"line {line}: imports {target}, which is in no layer")
        elif other not in allowed(unit):
            problems.append(f"line {line}: {unit} imports {target} ({other})")
    return problems


def modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def violations() -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for path in modules():
        module = module_name(path)
        if module in EXEMPT:
            continue
        problems = problems_of(module, imported_modules(path))
        if problems:
            out[f"{module} ({path.relative_to(PACKAGE.parent)})"] = problems
    return out


def test_the_layer_test_sees_the_package():
    names = {module_name(p) for p in modules()}
    for unit in BASE + LAYERS:
        assert f"rik_pin.{unit}" in names or unit == "_native"  # compiled: no .py source
    assert "rik_pin.loops.spec" in names and "rik_pin.kinematics.arm" in names
    assert module_name(PACKAGE / "loops" / "__init__.py") == "rik_pin.loops"
    spec = {name for _, name in imported_modules(PACKAGE / "loops" / "spec.py")}
    # relative imports resolved: from ..kinematics, from .base, from .._enums
    assert {"rik_pin.kinematics", "rik_pin.loops.base", "rik_pin._enums"} <= spec
    init = {name for _, name in imported_modules(PACKAGE / "loops" / "__init__.py")}
    assert "rik_pin.loops.base" in init  # "." in a package's __init__ is the package itself


def test_relative_imports_resolve():
    source = """
from ..solver import solve
from . import shapes
from .scene import Scene
from .. import errors, scores
import rik_pin.study.plots
import numpy
from rik_pin.loops import line

def later():
    from ..study import runner
"""
    assert sorted(imports_of(source, "rik_pin.viz.live")) == [
        (2, "rik_pin.solver"),
        (3, "rik_pin.viz"),
        (4, "rik_pin.viz.scene"),
        (5, "rik_pin.errors"),
        (5, "rik_pin.scores"),
        (6, "rik_pin.study.plots"),
        (8, "rik_pin.loops"),
        (11, "rik_pin.study"),
    ]
    # in a package's __init__, "." is the package itself
    assert imports_of("from . import arm", "rik_pin.kinematics", is_package=True) == [
        (1, "rik_pin.kinematics")
    ]
    assert imports_of("from .arm import Arm", "rik_pin.kinematics", is_package=True) == [
        (1, "rik_pin.kinematics.arm")
    ]
    assert imports_of("from .. import Arm", "rik_pin.loops.spec") == [(1, "rik_pin.Arm")]


def test_violations_are_reported_by_module():
    """The check itself fails on bad imports (a guard against a test that passes vacuously)."""
    bad_viz = imports_of(
        "from ..scores import entry_scores\nfrom ..solver import solve", "rik_pin.viz.live"
    )
    assert problems_of("rik_pin.viz.live", bad_viz) == [
        "line 1: viz imports rik_pin.scores (scores)"
    ]
    bad_study = imports_of("def f():\n    from ..viz import scene", "rik_pin.study.report")
    assert problems_of("rik_pin.study.report", bad_study) == [
        "line 2: study imports rik_pin.viz (viz)"
    ]
    upward = imports_of("from ..loops import line", "rik_pin.kinematics.arm")
    assert problems_of("rik_pin.kinematics.arm", upward) == [
        "line 1: kinematics imports rik_pin.loops (loops)"
    ]
    base = imports_of("from .kinematics import Arm", "rik_pin._io")
    assert problems_of("rik_pin._io", base) == [
        "line 1: _io imports rik_pin.kinematics (kinematics)"
    ]
    assert problems_of("rik_pin.errors", imports_of("from ._enums import x", "rik_pin.errors"))
    top = imports_of("from .. import Arm", "rik_pin.loops.spec")
    assert problems_of("rik_pin.loops.spec", top) == [
        "line 1: imports rik_pin.Arm, which is in no layer"
    ]
    assert problems_of("rik_pin.extras", []) == ["rik_pin.extras belongs to no layer"]
    uses_reference = imports_of("from ..reference import solve", "rik_pin.job.run")
    assert problems_of("rik_pin.job.run", uses_reference) == [
        "line 1: job imports rik_pin.reference (reference)"
    ]
    fine = imports_of(
        "from ..errors import X\nfrom .._values import V\nfrom . import base", "rik_pin.loops.spec"
    )
    assert problems_of("rik_pin.loops.spec", fine) == []


def test_allowed_layers():
    assert allowed("errors") == {"errors"}
    assert allowed("_io") == {"_io", "errors"}
    assert allowed("kinematics") == {"kinematics", *BASE}
    assert "kinematics" in allowed("loops") and "loops" not in allowed("kinematics")
    assert {"kinematics", "loops", "solver"} <= allowed("viz")
    assert not {"scores", "study"} & allowed("viz")
    assert not {"viz", "cli"} & allowed("study")
    assert allowed("cli") == set(BASE + LAYERS) - {"reference"}
    # the reference uses the capabilities it shares; nothing in the library uses it
    assert {"solver", "scores"} <= allowed("reference")
    assert not any("reference" in allowed(unit) for unit in BASE + LAYERS if unit != "reference")


def test_every_layer_imports_only_from_below():
    found = violations()
    report = "\n".join(
        f"{module}:\n  " + "\n  ".join(problems) for module, problems in sorted(found.items())
    )
    assert not found, f"layering violations:\n{report}"


# --- import cycles --------------------------------------------------------------------------
def _is_type_checking(test: ast.expr) -> bool:
    """``TYPE_CHECKING`` or ``typing.TYPE_CHECKING``."""
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def graph_imports(
    source: str,
    module: str,
    known: set[str],
    is_package: bool = False,
    type_checking: bool = True,
) -> list[tuple[int, str]]:
    """(line, module) of every rik_pin import in ``source``, imports inside functions included.

    Those under ``if TYPE_CHECKING:`` count only with ``type_checking`` (its ``else`` always
    counts). ``from package import name`` is an import of ``package.name`` where that is a
    module in ``known``, else of ``package`` itself.
    """
    package = module if is_package else module.rpartition(".")[0]
    found: list[tuple[int, str]] = []

    def visit(node: ast.AST) -> None:
        if not type_checking and isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.extend((node.lineno, alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")[: len(package.split(".")) - node.level + 1]
            target = ".".join(base + [node.module] if node.module else base)
            if not node.level:
                target = node.module or ""
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                found.append((node.lineno, sub if sub in known else target))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(source))
    return [(line, name) for line, name in found if name.split(".")[0] == "rik_pin"]


def import_graph(type_checking: bool = True) -> dict[str, dict[str, int]]:
    """Every module of the package -> {module it imports: first line} (:func:`graph_imports`)."""
    paths = {module_name(path): path for path in modules()}
    graph: dict[str, dict[str, int]] = {}
    for module, path in paths.items():
        edges: dict[str, int] = {}
        source = path.read_text()
        package = path.name == "__init__.py"
        for line, target in graph_imports(source, module, set(paths), package, type_checking):
            if target in paths and target != module:
                edges.setdefault(target, line)
        graph[module] = edges
    return graph


def find_cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """One shortest cycle per strongly connected set of modules, each as [a, b, ..., a].

    Tarjan's strongly connected components, then a breadth-first search within each from
    its first module (in sorted order); cycles sorted by their first module.
    """
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def connect(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for other in sorted(graph.get(node, {})):
            if other not in index:
                connect(other)
                low[node] = min(low[node], low[other])
            elif other in on_stack:
                low[node] = min(low[node], index[other])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            connect(node)
    cycles = []
    for component in components:
        start, inside = component[0], set(component)
        paths = {start: [start]}
        queue = [start]
        while queue:
            node = queue.pop(0)
            for other in sorted(graph[node]):
                if other == start:
                    cycles.append([*paths[node], start])
                    queue = []
                    break
                if other in inside and other not in paths:
                    paths[other] = [*paths[node], other]
                    queue.append(other)
    return sorted(cycles)


def describe_cycle(cycle: list[str], graph: dict[str, dict[str, int]]) -> str:
    """``a -> b (line 12) -> a (line 30)``: each step with the line of its import."""
    steps = [cycle[0]]
    steps += [f"{b} (line {graph[a][b]} of {a})" for a, b in zip(cycle, cycle[1:], strict=False)]
    return " -> ".join(steps)


def test_the_cycle_finder_finds_and_names_cycles():
    """The checks on synthetic sources (a guard against a test that passes vacuously)."""
    known = {"rik_pin.a", "rik_pin.a.x", "rik_pin.a.y", "rik_pin.b"}
    source = """
from typing import TYPE_CHECKING
from . import x
from .y import Y
import rik_pin.b
if TYPE_CHECKING:
    from rik_pin.c import C
else:
    from rik_pin.d import D

def later():
    from .. import errors
"""
    assert graph_imports(source, "rik_pin.a", known, is_package=True) == [
        (3, "rik_pin.a.x"),
        (4, "rik_pin.a.y"),
        (5, "rik_pin.b"),
        (7, "rik_pin.c"),
        (9, "rik_pin.d"),
        (12, "rik_pin"),
    ]
    runtime = graph_imports(source, "rik_pin.a", known, is_package=True, type_checking=False)
    assert (7, "rik_pin.c") not in runtime and (9, "rik_pin.d") in runtime
    graph = {
        "rik_pin.a": {"rik_pin.b": 3},
        "rik_pin.b": {"rik_pin.c": 4},
        "rik_pin.c": {"rik_pin.a": 5, "rik_pin.d": 6},
        "rik_pin.d": {},
        "rik_pin.e": {"rik_pin.f": 1},
        "rik_pin.f": {"rik_pin.e": 2},
    }
    cycles = find_cycles(graph)
    assert cycles == [
        ["rik_pin.a", "rik_pin.b", "rik_pin.c", "rik_pin.a"],
        ["rik_pin.e", "rik_pin.f", "rik_pin.e"],
    ]
    assert describe_cycle(cycles[1], graph) == (
        "rik_pin.e -> rik_pin.f (line 1 of rik_pin.e) -> rik_pin.e (line 2 of rik_pin.f)"
    )
    assert find_cycles({"rik_pin.a": {"rik_pin.b": 1}, "rik_pin.b": {}}) == []


def test_the_graph_covers_the_package_and_its_function_level_imports():
    graph = import_graph()
    assert set(graph) == {module_name(path) for path in modules()}
    assert {"rik_pin.timing.profile", "rik_pin.solver.native"} <= set(graph["rik_pin.timing.topp"])
    # edges whose import sits inside a function (the CLI's lazy imports of viz, ...) are in it
    inner = [
        (module, target)
        for module, path in ((module_name(p), p) for p in modules())
        for target in graph[module]
        if _imported_in_a_function(path.read_text(), target, module)
    ]
    assert inner, "no function-level import found: the graph would miss them"


def _imported_in_a_function(source: str, target: str, module: str) -> bool:
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            body = ast.Module(body=node.body, type_ignores=[])
            names = {name for _, name in graph_imports(ast.unparse(body), module, {target})}
            if target in names:
                return True
    return False


def test_the_imports_that_run_have_no_cycle():
    graph = import_graph(type_checking=False)
    cycles = find_cycles(graph)
    report = "\n".join(describe_cycle(cycle, graph) for cycle in cycles)
    assert not cycles, f"import cycles between modules:\n{report}"


def test_the_import_graph_has_no_cycle_with_type_checking_imports():
    graph = import_graph()
    cycles = find_cycles(graph)
    report = "\n".join(describe_cycle(cycle, graph) for cycle in cycles)
    assert not cycles, f"import cycles between modules (TYPE_CHECKING imports count):\n{report}"


def test_only_the_reference_imports_toppra():
    """toppra is the tests' oracle (a test extra): no module outside ``reference`` imports it,
    at any level, ``TYPE_CHECKING`` included."""
    found = []
    for path in modules():
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module or ""]
            if any(name.split(".")[0] == "toppra" for name in names):
                found.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}")
    outside = [where for where in found if not where.startswith("rik_pin/reference/")]
    assert found and not outside, f"toppra imported outside rik_pin/reference: {outside}"
    assert not any(where.startswith("rik_pin/reference/__init__.py") for where in found)


# --- public names --------------------------------------------------------------------------
PUBLIC = ["rik_pin", *(f"rik_pin.{layer}" for layer in LAYERS)]


@pytest.mark.parametrize("name", PUBLIC)
def test_all_is_sorted_unique_and_every_name_exists(name):
    module = importlib.import_module(name)
    names = list(module.__all__)
    assert names == sorted(names), f"{name}.__all__ is not sorted"
    assert len(names) == len(set(names)), f"{name}.__all__ repeats names"
    missing = [n for n in names if not hasattr(module, n)]
    assert not missing, f"{name}.__all__ names missing attributes: {missing}"


def test_every_subpackage_is_checked():
    subpackages = {f"rik_pin.{p.parent.name}" for p in PACKAGE.glob("*/__init__.py")}
    assert subpackages == set(PUBLIC) - {"rik_pin"}
