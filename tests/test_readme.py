"""The README's Python examples run as written (in order, in one namespace)."""

import re

from conftest import ROOT


def test_readme_python_examples_run(monkeypatch, tmp_path):
    for folder in ("examples", "urdf"):  # the README's relative paths, outputs in tmp_path
        (tmp_path / folder).symlink_to(ROOT / folder)
    monkeypatch.chdir(tmp_path)
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 3
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102 - our own README
    assert namespace["result"].converged
    assert namespace["best"].converged
    assert (tmp_path / "panda.npz").is_file() and (tmp_path / "panda_cycle.csv").is_file()


def test_readme_quick_start_has_the_two_commands():
    text = (ROOT / "README.md").read_text()
    quick = text.split("## Quick start", 1)[1].split("```", 2)[1]
    lines = [line for line in quick.splitlines()[1:] if line.strip()]
    assert len(lines) == 2
    assert "python scripts/solve.py --urdf urdf/pend5.urdf" in lines[0]
    assert lines[1].endswith("python -m pytest")
    ci = (ROOT / ".ci" / "run").read_text()
    assert lines[0] in ci and lines[1] in ci  # CI runs them verbatim
