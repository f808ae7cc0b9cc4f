"""Study outputs: candidates.csv, summary.json, report.md and the figures."""

import csv
import dataclasses
import json

import numpy as np
import pytest

from rik_pin.scores import Score, Variant
from rik_pin.study import table1_row, write_outputs
from rik_pin.study.runner import COST_METHOD

SCORES = [s.value for s in Score]


def strict_json(path):
    def refuse(token):
        raise AssertionError(f"{path.name} holds {token}: not strict JSON")

    return json.loads(path.read_text(), parse_constant=refuse)


@pytest.fixture(scope="module")
def outputs(tmp_path_factory, unit_task1, unit_table1):
    out = tmp_path_factory.mktemp("study")
    report = write_outputs([unit_task1, unit_table1], out, command="rik-pin study --test")
    return out, report


def test_write_outputs_writes_every_file(outputs):
    out, report = outputs
    assert report == out / "report.md"
    for name in ("candidates.csv", "summary.json", "report.md"):
        assert (out / name).stat().st_size > 0
    for name in ("task1_coefficients.png", "task1_scatter.png", "task1_postures.png", "table1.png"):
        data = (out / "figures" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    leftovers = [p.name for p in out.rglob("*") if p.name.startswith(".")]
    assert leftovers == []  # every temporary file was renamed into place


def test_candidates_csv_follows_the_schema(outputs, unit_task1, unit_table1):
    out, _ = outputs
    with (out / "candidates.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    expected = ["task", "R", "candidate", "status", "length_deg", "cycle_time"]
    for variant in ("q0", "0m", "band"):
        expected += [f"{s}_{variant}" for s in SCORES]
    expected += ["q0", "q_m"]
    assert list(rows[0]) == expected
    assert len(rows) == len(unit_task1.q0) + len(unit_table1.q0)
    first = rows[0]
    assert (first["task"], float(first["R"]), first["candidate"]) == ("1", 0.1, "0")
    q0 = np.array(first["q0"].split(), dtype=float)
    np.testing.assert_allclose(q0, unit_task1.q0[0], atol=1e-11)
    q_m = np.array(first["q_m"].split(), dtype=float)
    np.testing.assert_allclose(q_m, unit_task1.q_m[0], atol=1e-11)
    assert float(first["length_deg"]) == pytest.approx(unit_task1.length_deg[0])
    for variant in Variant:
        for score in Score:
            assert float(first[f"{score.value}_{variant.value}"]) == pytest.approx(
                unit_task1.scores(variant)[0, score.column]
            )
    assert {r["task"] for r in rows[len(unit_task1.q0) :]} == {"0"}


def test_summary_json_follows_the_schema(outputs, unit_table1):
    out, _ = outputs
    summary = strict_json(out / "summary.json")
    assert set(summary) == {
        "tasks",
        "correlations",
        "regret",
        "regret_rules",
        "cost_method",
        "failed_units",
        "optimizer",
        "table1",
        "claims",
    }
    assert summary["cost_method"] == COST_METHOD
    assert set(summary["tasks"]) == {"0", "1"}
    assert summary["tasks"]["1"]["R"][0] == 0.1
    assert {c["task"] for c in summary["correlations"]} == {1}  # Table 1 has no correlations
    assert len(summary["correlations"]) == 3 * len(Score)
    assert set(summary["correlations"][0]) == {
        "task",
        "R",
        "score",
        "variant",
        "pearson",
        "spearman",
        "count",
    }
    row = table1_row(unit_table1)
    assert summary["table1"]["ours"] == [pytest.approx(row.as_dict())]
    assert summary["table1"]["paper"]["4.0"]["entries"] == 326
    [optimizer] = summary["optimizer"]
    assert optimizer["task"] == 1 and optimizer["ratio"] == pytest.approx(
        optimizer["optimized_deg"] / optimizer["best_sampled_deg"]
    )


def test_report_md_links_what_was_written(outputs):
    out, report = outputs
    text = report.read_text()
    assert "Produced by `rik-pin study --test`." in text
    assert "## Table 1" in text and "## Task 1:" in text
    for link in ("figures/task1_coefficients.png", "figures/table1.png"):
        assert link in text and (out / link).exists()
    assert "| 4 |" in text  # the Table 1 row of R = 4


def test_nan_becomes_an_empty_cell_and_null(tmp_path, make_unit):
    unit = make_unit([10.0, np.nan, 30.0, 40.0, 25.0], task=1, R=0.2)
    write_outputs([unit], tmp_path)
    with (tmp_path / "candidates.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert rows[1]["length_deg"] == "" and rows[1]["status"] == "node_cap"
    assert float(rows[0]["length_deg"]) == 10.0
    summary = strict_json(tmp_path / "summary.json")
    assert summary["regret"] and all(r["regret"] is not None for r in summary["regret"])


def test_custom_task_report_names_the_arm(tmp_path, ur5_task, unit_ur5, monkeypatch):
    from rik_pin.study import plots

    titles = []
    real = plots.plot_coefficients

    def plot(*args, title=None, **kwargs):
        titles.append(title)
        return real(*args, title=title, **kwargs)

    monkeypatch.setattr(plots, "plot_coefficients", plot)
    report = write_outputs([unit_ur5], tmp_path, tasks={100: ur5_task})
    text = report.read_text()
    title = "ur5 (xyz), rectangle of size R in the tool frame"
    assert ur5_task.title == title
    assert (
        text.splitlines()[0] == f"# rik_pin study of {title}: correlation of Q-loop length "
        "with fast scores"
    )
    assert f"## {title}\n" in text and titles == [title]  # the section and its figure
    # another arm is not judged against the paper's claims about its pendulums and arm22
    assert "Task 100" not in text and "task 100" not in text
    assert "paper's claims" not in text and "supported" not in text
    summary = strict_json(tmp_path / "summary.json")
    assert summary["claims"] == []
    assert "| ur5 rectangle max regret |" in text or not summary["regret_rules"]
    assert (tmp_path / "figures" / "task100_postures.png").exists()
    assert set(summary["tasks"]) == {"100"}


def test_the_papers_tasks_keep_their_numbers_and_claims(outputs):
    _, report = outputs
    text = report.read_text()
    assert text.startswith("# rik_pin study: correlation of Q-loop length with fast scores")
    assert "## The paper's claims against our numbers" in text
    assert "## Task 1: " in text and "| task 1 max regret |" in text


def test_a_collision_study_counts_rejected_entries_apart_from_solved_loops(
    tmp_path, panda_collision_task, unit_panda_collisions, capsys
):
    from rik_pin.cli.collisions import report_study_collisions

    unit = unit_panda_collisions
    entries = len(unit.q0)
    prechecked = np.array([s.startswith("collision: pre-check:") for s in unit.status])
    assert prechecked.any() and not prechecked.all()  # the case of the issue
    # real properties of what was solved: the rejected entries took no solving time
    np.testing.assert_array_equal(unit.prechecked, prechecked)
    np.testing.assert_array_equal(unit.solved, ~prechecked)
    assert (unit.solve_seconds[unit.solved] > 0).all()
    assert (unit.solve_seconds[prechecked] == 0).all()
    solved, rejected = int(unit.solved.sum()), int(prechecked.sum())
    assert solved + rejected == entries
    text = write_outputs([unit], tmp_path, tasks={100: panda_collision_task}).read_text()
    assert (
        f"1 units (task, R), {entries} entries: {solved} loops solved, "
        f"{int(unit.converged.sum())} converged and collision-free, {rejected} entries rejected "
        "by the collision pre-check (not solved). "
    ) in text
    assert f"{entries} loops solved" not in text
    report_study_collisions([unit])
    along = int((unit.collided & ~prechecked).sum())
    assert (
        f"collisions: {along} of {solved} solved loops collide along the loop; {rejected} of "
        f"{entries} entries were rejected by the pre-check"
    ) in capsys.readouterr().out


def test_entries_rejected_off_the_loop_are_not_counted_as_solved(tmp_path, make_unit):
    unit = make_unit([10.0, np.nan, 30.0, np.nan, 25.0], task=1, R=0.2)
    statuses = ("converged", "rejected: q0 is off the loop", "converged", "node_cap", "converged")
    unit = dataclasses.replace(unit, status=statuses)
    assert unit.solved.tolist() == [True, False, True, True, True]
    text = write_outputs([unit], tmp_path).read_text()
    assert "5 entries: 4 loops solved, 3 converged, 1 entries rejected before solving" in text


def test_table1_alone_writes_a_report_without_a_regret_section(tmp_path, unit_table1):
    text = write_outputs([unit_table1], tmp_path).read_text()
    assert "## Table 1" in text
    assert "regret" not in text.split("## Table 1", 1)[1].lower()


def test_report_states_how_the_cost_side_was_measured(outputs):
    _, report = outputs
    assert f"Cost side measured as: {COST_METHOD}." in report.read_text()


def test_candidates_csv_is_what_the_csv_module_writes(make_unit, unit_task1):
    """The unit-at-a-time text equals csv.writer's, row by row, with quoting, NaN, inf and
    -inf (empty cells) and the %.12g joint values."""
    import io

    from rik_pin.study.report import candidate_header, candidates_csv

    scores = np.array([[1.5, np.inf, -np.inf, np.nan, 1e-300], [2.0, 3.0, 4.0, 5.0, 6.0]])
    odd = make_unit(
        [12.25, np.nan], scores, task=3, R=0.35, status=("converged", 'collision: "a", b'),
        cycle_time=np.array([0.5, np.nan]),
    )  # fmt: skip
    units = [unit_task1, odd]
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(candidate_header())
    for unit in units:
        T = [np.nan] * len(unit.q0) if unit.cycle_time is None else unit.cycle_time
        tables = [unit.scores(variant) for variant in Variant]
        for i in range(len(unit.q0)):
            row = [unit.task, unit.R, i, unit.status[i], float(unit.length_deg[i]), float(T[i])]
            row += [float(v) for table in tables for v in table[i]]
            row = ["" if isinstance(v, float) and not np.isfinite(v) else v for v in row]
            row += [" ".join(format(v, ".12g") for v in Q[i]) for Q in (unit.q0, unit.q_m)]
            writer.writerow(row)
    assert candidates_csv(units) == buffer.getvalue()
