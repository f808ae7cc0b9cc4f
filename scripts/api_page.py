"""Write docs/api.md: every name of ``rik_pin.__all__``, by layer, with its first docstring line.

python scripts/api_page.py            # rewrite docs/api.md
python scripts/api_page.py --check    # exit 1 if docs/api.md is out of date
"""

from __future__ import annotations

import argparse
import inspect
import re
import sys
from pathlib import Path

PAGE = Path(__file__).resolve().parents[1] / "docs" / "api.md"


#: Layers in the page's order, with a sentence on each.
LAYERS: dict[str, str] = {
    "job": "The whole solve as one value, run in one place.",
    "kinematics": "Arms: loading, task maps, limits, start postures.",
    "loops": "X-loops: the closed task-space paths.",
    "solver": "The elastic band, Newton, entry sampling and reach checks.",
    "collision": "Collision models, obstacle scenes and checks along loops.",
    "timing": "Periodic splines and time-optimal cycles.",
    "scores": "Scores of entry configurations before any loop is solved.",
    "errors": "Errors: one base class, RikError, and its named subclasses.",
}


def _layer(value: object, name: str) -> str:
    module = getattr(value, "__module__", None) or ""
    if not module.startswith("rik_pin."):
        import rik_pin

        for layer in LAYERS:  # constants: the layer that re-exports them
            package = getattr(rik_pin, layer, None)
            if package is not None and name in getattr(package, "__all__", ()):
                return layer
        return "other"
    return module.split(".")[1]


def _summary(value: object) -> str:
    if not (inspect.isclass(value) or inspect.isfunction(value)):
        return f"constant ({type(value).__name__})"
    doc = inspect.getdoc(value) or ""
    line = doc.strip().splitlines()[0] if doc.strip() else ""
    line = re.sub(r":\w+:`~?(?:[\w.]*\.)?([\w]+)`", r"`\1`", line)  # Sphinx roles
    return line.replace("``", "`")


def api_page() -> str:
    """The Markdown text of the page."""
    import rik_pin

    groups: dict[str, list[str]] = {}
    for name in rik_pin.__all__:
        value = getattr(rik_pin, name)
        groups.setdefault(_layer(value, name), []).append(name)
    lines = [
        "# rik_pin API",
        "",
        f"`import rik_pin as rk` gives these {len(rik_pin.__all__)} names (`rik_pin.__all__`); "
        "each layer's package (`rik_pin.solver`, ...) has more. Written by "
        "`python scripts/api_page.py` from the docstrings.",
        "",
    ]
    for layer in [*LAYERS, *sorted(set(groups) - set(LAYERS))]:
        names = groups.get(layer)
        if not names:
            continue
        lines += [f"## `rik_pin.{layer}`", "", LAYERS.get(layer, ""), ""]
        lines += ["| name | what it is |", "| --- | --- |"]
        for name in names:
            text = _summary(getattr(rik_pin, name)).replace("|", "\\|")
            lines.append(f"| `{name}` | {text} |")
        lines.append("")
    return "\n".join(lines)


def main() -> int:
    """Write or check the page; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check the page is current")
    args = parser.parse_args()
    text = api_page()
    if args.check:
        current = PAGE.read_text() if PAGE.is_file() else ""
        if current != text:
            print(f"{PAGE} is out of date: run python scripts/api_page.py", file=sys.stderr)
            return 1
        return 0
    PAGE.write_text(text)
    print(f"wrote {PAGE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
