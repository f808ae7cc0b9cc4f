"""The study's figures: what a reader sees named as the report names it."""

from __future__ import annotations

import numpy as np

from rik_pin.study import plots


def test_the_scatter_legend_names_the_variants_as_the_tables_do(make_unit, tmp_path, monkeypatch):
    drawn = []

    def keep(fig, path):
        drawn.append(fig)
        return path

    monkeypatch.setattr(plots, "_save", keep)
    rng = np.random.default_rng(4)
    unit = make_unit([10.0, 20.0, 30.0, 45.0], rng.uniform(1, 2, size=(4, 5)))
    plots.plot_scatter(unit, tmp_path / "scatter.png")
    (fig,) = drawn
    legend = fig.axes[0].get_legend()
    assert [t.get_text() for t in legend.get_texts()] == ["q0", "0+m", "band"]
    assert len(fig.axes) == len(plots.SCORES)


def test_a_figure_is_written_as_a_png_file(make_unit, tmp_path):
    rng = np.random.default_rng(5)
    unit = make_unit([10.0, 20.0, 30.0, 45.0], rng.uniform(1, 2, size=(4, 5)))
    path = plots.plot_scatter(unit, tmp_path / "scatter.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
