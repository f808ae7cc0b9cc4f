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
