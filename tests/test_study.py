import csv
import json
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from rik_pin.metrics import SCORES
from rik_pin.report import write_outputs
from rik_pin.study import (
    StudyOptions,
    UnitResult,
    correlations,
    regrets,
    run_sweep,
    run_unit,
    table1_row,
    unit_key,
)

SMALL = StudyOptions(pend3_grid_deg=8.0, pend5_grid_deg=45.0, arm22_samples=30)


@pytest.fixture(scope="module")
def unit_task1():
    return run_unit(1, 0.1, SMALL)


def test_unit_records_every_candidate(unit_task1):
    unit = unit_task1
    n = len(unit.q0)
    assert n > 20
    assert unit.scores_q0.shape == unit.scores_qm.shape == (n, len(SCORES))
    assert unit.converged.all()
    assert np.all(unit.length_deg > 0)
    assert np.all(unit.solve_seconds > 0) and unit.qm_seconds > 0
    assert np.isfinite(unit.optimized_length_deg)


def test_e4_correlates_positively_for_a_short_line(unit_task1):
    # the paper's central finding, on a coarse grid: for R = 0.1, PCC(L, e4) is near +1
    by = {(c.score, c.variant): c for c in correlations(unit_task1)}
    assert by[("e4", "q0")].pearson > 0.9
    assert by[("e4", "0m")].pearson > 0.9
    assert by[("lhat", "0m")].spearman > 0.9
    assert by[("e4", "q0")].count == len(unit_task1.q0)


def test_regret_is_at_least_one_and_exact_for_full_k(unit_task1):
    rows = regrets(unit_task1, top_k=(1, len(unit_task1.q0)))
    assert all(r.regret >= 1.0 for r in rows)
    full = [r for r in rows if r.k == len(unit_task1.q0)]
    assert all(r.regret == 1.0 for r in full)


def test_unit_round_trips_through_json(unit_task1):
    back = UnitResult.from_dict(
        json.loads(json.dumps(unit_task1.to_dict(), default=lambda a: a.tolist()))
    )
    np.testing.assert_array_equal(back.length_deg, unit_task1.length_deg)
    np.testing.assert_array_equal(back.scores_qm, unit_task1.scores_qm)
    assert back.status == unit_task1.status


def test_sweep_resumes_and_records_failures(tmp_path):
    units = [(1, 0.1), (99, 0.1)]  # task 99 does not exist: recorded, the sweep goes on
    with ThreadPoolExecutor(max_workers=1) as pool:
        results = run_sweep(units, tmp_path, executor=pool, options=SMALL, progress=False)
    assert [r.key for r in results] == [unit_key(1, 0.1)]
    error = (tmp_path / "units" / f"{unit_key(99, 0.1)}.error.txt").read_text()
    assert "unknown paper task 99" in error and "valid choices" in error
    saved = tmp_path / "units" / f"{unit_key(1, 0.1)}.json"
    stamp = saved.stat().st_mtime_ns

    class Refuse(ThreadPoolExecutor):
        def submit(self, fn, *args, **kwargs):
            assert args[0] == 99, "a finished unit was run again"
            return super().submit(fn, *args, **kwargs)

    with Refuse(max_workers=1) as pool:
        again = run_sweep(units, tmp_path, executor=pool, options=SMALL, progress=False)
    assert saved.stat().st_mtime_ns == stamp
    np.testing.assert_array_equal(again[0].length_deg, results[0].length_deg)


def _table(units):
    return [(u.task, u.R, u.status, u.length_deg.tolist(), u.scores_q0.tolist()) for u in units]


def test_process_pool_and_dask_give_the_same_table(tmp_path):
    import distributed  # the test extra installs it: no silent skip

    units = [(1, 0.1), (4, 0.2)]
    local = run_sweep(units, tmp_path / "pool", jobs=2, options=SMALL, progress=False)
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask = run_sweep(
            units, tmp_path / "dask", executor=client.get_executor(), options=SMALL, progress=False
        )
    assert _table(local) == _table(dask)


def test_outputs_follow_the_schema(tmp_path, unit_task1):
    table1 = run_unit(0, 4.0, SMALL)
    report = write_outputs([unit_task1, table1], tmp_path, command="test")
    with (tmp_path / "candidates.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    expected = ["task", "R", "candidate", "status", "length_deg"]
    for variant in ("q0", "0m", "band"):
        expected += [f"{s}_{variant}" for s in SCORES]
    expected += ["q0", "q_m"]
    assert list(rows[0]) == expected
    assert len(rows) == len(unit_task1.q0) + len(table1.q0)
    first = rows[0]
    q0 = np.array(first["q0"].split(), dtype=float)
    np.testing.assert_allclose(q0, unit_task1.q0[0], atol=1e-11)
    assert float(first["length_deg"]) == pytest.approx(unit_task1.length_deg[0])
    assert float(first["lhat_band"]) == pytest.approx(
        unit_task1.scores("band")[0, SCORES.index("lhat")]
    )
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert {"correlations", "regret", "regret_rules", "optimizer", "table1", "claims"} <= set(
        summary
    )
    row = table1_row(table1)
    assert summary["table1"]["ours"][0]["entries"] == row.entries
    assert summary["table1"]["paper"]["4.0"]["entries"] == 326
    text = report.read_text()
    assert "Table 1" in text and "figures/task1_coefficients.png" in text
    for name in ("task1_coefficients.png", "task1_scatter.png", "task1_postures.png", "table1.png"):
        assert (tmp_path / "figures" / name).stat().st_size > 10_000
