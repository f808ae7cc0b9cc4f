"""The study with cycle times: T per candidate in the unit and candidates.csv, its
correlation with L and the scores, and the regret of choosing by score in seconds."""

import csv

import numpy as np
import pytest

from rik_pin.study import (
    StudyOptions,
    load_unit,
    run_sweep,
    run_unit,
    time_correlations,
    time_regrets,
    write_outputs,
)
from rik_pin.study.statistics import LENGTH
from rik_pin.timing import TimingOptions


def test_time_correlations_and_regret_on_a_synthetic_unit(make_unit):
    lengths = [10.0, 12.0, 14.0, 16.0, 18.0]
    cycle = [1.1, 1.0, 1.3, 1.4, 1.6]  # the shortest loop is not the fastest
    scores = np.tile(np.array([5.0, 4.0, 3.0, 2.0, 1.0])[:, None], (1, 5))  # anti-correlated
    unit = make_unit(lengths, scores=scores, cycle_time=cycle)
    corr = {(c.against, c.variant): c for c in time_correlations(unit)}
    length = corr[(LENGTH, "")]
    assert length.count == 5
    assert length.pearson == pytest.approx(np.corrcoef(cycle, lengths)[0, 1])
    assert length.spearman == pytest.approx(0.9)
    assert corr[("e1", "q0")].pearson == pytest.approx(np.corrcoef(cycle, scores[:, 0])[0, 1])
    regret = {(r.chooser, r.variant, r.k): r for r in time_regrets(unit, (1, 2))}
    assert regret[(LENGTH, "", 1)].seconds == pytest.approx(0.1)  # shortest: 1.1 s vs 1.0 s
    assert regret[(LENGTH, "", 2)].seconds == 0.0
    assert regret[("e1", "q0", 1)].seconds == pytest.approx(0.6)  # lowest score: 1.6 s
    assert regret[("e1", "q0", 1)].ratio == pytest.approx(1.6)


def test_untimed_units_have_no_time_statistics(make_unit):
    unit = make_unit([10.0, 12.0, 14.0])
    assert time_correlations(unit) == [] and time_regrets(unit) == []


def test_unconverged_candidates_are_left_out(make_unit):
    unit = make_unit([10.0, np.nan, 14.0, 15.0], cycle_time=[2.0, 0.1, 1.0, 3.0])
    regret = {(r.chooser, r.variant, r.k): r for r in time_regrets(unit, (1,))}
    assert regret[(LENGTH, "", 1)].seconds == pytest.approx(1.0)  # 0.1 s is not a loop
    assert time_correlations(unit)[0].count == 3


def test_a_timed_sweep_writes_cycle_times_and_the_report_section(tmp_path, small_options):
    options = StudyOptions(
        pend3_grid_deg=16.0, pend5_grid_deg=45.0, arm22_samples=10, band=small_options.band,
        timing=TimingOptions(),
    )  # fmt: skip
    units = run_sweep([(1, 0.1)], tmp_path, options=options, progress=False)
    unit = units[0]
    assert unit.cycle_time is not None
    assert np.all(np.isfinite(unit.cycle_time[unit.converged]))
    assert np.all(unit.cycle_time[unit.converged] > 0)
    again = load_unit(tmp_path / "units" / f"{unit.key}.json")
    assert again == unit
    report = write_outputs(units, tmp_path).read_text()
    assert "## Cycle time" in report and "regret by L, k=1 [s]" in report
    with (tmp_path / "candidates.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    written = np.array([float(r["cycle_time"]) for r in rows if r["status"] == "converged"])
    np.testing.assert_allclose(written, unit.cycle_time[unit.converged], rtol=1e-12)


def test_an_untimed_unit_file_is_rerun_when_timing_is_asked(tmp_path, small_options):
    plain = StudyOptions(pend3_grid_deg=16.0, band=small_options.band)
    first = run_sweep([(1, 0.1)], tmp_path, options=plain, progress=False)[0]
    assert first.cycle_time is None
    timed = StudyOptions(pend3_grid_deg=16.0, band=small_options.band, timing=TimingOptions())
    second = run_sweep([(1, 0.1)], tmp_path, options=timed, progress=False)[0]
    assert second.cycle_time is not None
    assert np.array_equal(second.length_deg, first.length_deg, equal_nan=True)
    assert run_unit(1, 0.1, plain).cycle_time is None
