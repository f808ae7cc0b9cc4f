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
    used = set(re.findall(r"\brk\.(\w+)", text))
    assert used, "the README shows the Python API as rk.NAME"
    assert used <= set(rik_pin.__all__), sorted(used - set(rik_pin.__all__))
