"""The study's figures: what a reader sees named as the report names it."""

from __future__ import annotations

import numpy as np

from rik_pin.study import plots


def test_the_scatter_legend_names_the_variants_as_the_tables_do(make_unit, tmp_path, monkeypatch):
    drawn = []

    def keep(fig, path, margins):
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


def _inside_and_apart(fig, margins):
    """Every axis with its labels inside the figure, the suptitle above every axis title."""
    fig.subplots_adjust(**margins)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    page = fig.bbox
    for ax in fig.axes:
        box = ax.get_tightbbox(renderer)
        assert box.x0 >= page.x0 - 1 and box.x1 <= page.x1 + 1, ax.get_title()
        assert box.y0 >= page.y0 - 1 and box.y1 <= page.y1 + 1, ax.get_title()
    if fig._suptitle is not None:
        bottom = fig._suptitle.get_window_extent(renderer).y0
        assert all(ax.title.get_window_extent(renderer).y1 <= bottom + 1 for ax in fig.axes)


def test_the_fixed_margins_leave_room_for_every_label(make_unit, monkeypatch, tmp_path):
    """The margins replace a layout engine: with labels as wide as the study's (three-digit
    lengths, scores up to thousands, negative coefficients) nothing is cut or overlaps."""
    from rik_pin import load_robot
    from rik_pin.study.statistics import Correlation, table1_row
    from rik_pin.study.tasks import PAPER_TABLE1

    checked = []

    def check(fig, path, margins):
        _inside_and_apart(fig, margins)
        checked.append(path.name)
        return path

    monkeypatch.setattr(plots, "_save", check)
    rng = np.random.default_rng(6)
    lengths = rng.uniform(100.0, 999.0, size=40)
    unit = make_unit(lengths, rng.uniform(0.001, 2500.0, size=(40, 5)), task=0, R=2.5)
    plots.plot_scatter(unit, tmp_path / "scatter.png")
    rows = [
        Correlation(4, R, score, variant, -0.99, 0.5, 40)
        for R in (0.1, 0.5, 1.1) for score in plots.SCORES for variant in ("q0", "0m", "band")
    ]  # fmt: skip
    plots.plot_coefficients(rows, 4, tmp_path / "coefficients.png", title="Task 4: a long title")
    arm = load_robot("pend3")
    plots.plot_postures(arm, make_unit(lengths[:10]), np.zeros((5, 2)), tmp_path / "p.png")
    plots.plot_table1([table1_row(unit)], PAPER_TABLE1, tmp_path / "table1.png")
    assert checked == ["scatter.png", "coefficients.png", "p.png", "table1.png"]
