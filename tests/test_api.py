"""The public API: the API page lists exactly ``rik_pin.__all__``, and the README uses only it."""

import re
import subprocess
import sys

import rik_pin
from conftest import ROOT


def test_api_page_is_current():
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "api_page.py"), "--check"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr


def test_api_page_lists_every_public_name_once():
    page = (ROOT / "docs" / "api.md").read_text()
    listed = re.findall(r"^\| `(\w+)` \|", page, flags=re.M)
    assert sorted(listed) == sorted(rik_pin.__all__)
    assert len(listed) == len(set(listed))


def test_the_readme_uses_public_names_only():
    text = (ROOT / "README.md").read_text()
    used = set(re.findall(r"\brk\.(\w+)(?:\.(\w+))?", text))
    assert used, "the README shows the Python API as rk.NAME"
    top = {name for name, _ in used if name not in rik_pin._LAYERS}
    assert top <= set(rik_pin.__all__), sorted(top - set(rik_pin.__all__))
    for layer, name in used:  # rk.LAYER.NAME: a public name of that layer
        if layer in rik_pin._LAYERS and name:
            assert name in getattr(rik_pin, layer).__all__, f"rk.{layer}.{name}"
