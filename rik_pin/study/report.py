"""Study outputs: ``candidates.csv``, ``summary.json``, PNG figures and ``report.md``.

Schema of ``candidates.csv`` (one row per task, R and candidate): ``task``, ``R`` [m],
``candidate`` (index within the unit), ``status``, ``length_deg`` (empty unless converged),
``cycle_time`` (time-optimal cycle time T [s]; empty unless converged and timed,
``rik-pin study --timing``), ``e1_q0`` ... ``e4_q0``, ``lhat_q0`` (scores at q0),
``e1_0m`` ... ``e4_0m``, ``lhat_0m`` (mean of the scores at q0 and q_m), ``e1_band`` ...
``lhat_band`` (mean over the coarse band's nodes), ``q0`` and ``q_m`` (space-separated joint
values [rad]).

``summary.json`` holds ``tasks`` (their definitions), ``correlations`` (one record per task,
R, score and variant with ``pearson``, ``spearman`` and ``count``), ``regret`` (task, R,
score, variant, k, regret, time_ratio), ``optimizer`` (per unit: best sampled L, the
optimised entry's L, times), ``table1`` (ours and the paper's rows), ``claims``,
``regret_rules`` (per selection rule: worst regret and time ratio over the tasks),
``cost_method`` (how the time ratios' seconds were measured) and ``failed_units``
(unit key -> the error that stopped it; empty when every unit finished);
with timing also ``time_correlations`` (task, R, against = a score or ``length``, variant,
pearson, spearman, count) and ``time_regret`` (task, R, chooser, variant, k, seconds, ratio).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from concurrent.futures import Executor, Future
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_json_atomic, write_text_atomic
from ..scores import Score, Variant
from .claims import by, check_claims, is_correlation_task, regret_summary
from .runner import SCATTER_R, UnitResult, worker_pool
from .statistics import (
    LENGTH,
    Correlation,
    Table1Row,
    TimeCorrelation,
    TimeRegret,
    correlations,
    regrets,
    table1_row,
    time_correlations,
    time_regrets,
)
from .tasks import PAPER_TABLE1, PAPER_TASKS, StudyTask


def candidate_header() -> list[str]:
    """The columns of ``candidates.csv``."""
    header = ["task", "R", "candidate", "status", "length_deg", "cycle_time"]
    for variant in Variant:
        header += [f"{score.value}_{variant.value}" for score in Score]
    return [*header, "q0", "q_m"]


def candidates_csv(units: Sequence[UnitResult]) -> str:
    """The text of ``candidates.csv``, exactly as the csv module would write it.

    Excel dialect, minimal quoting, CRLF; NaN and infinities as empty cells; floats as
    ``repr`` writes them, q0 and q_m as ``%.12g`` values separated by spaces. Built a unit
    at a time: each unit's numbers are formatted by one ``repr`` of their list, not cell by
    cell (a study writes about 10^6 cells).
    """
    lines = [",".join(candidate_header())]
    for unit in units:
        count = len(unit.q0)
        T = np.full(count, np.nan) if unit.cycle_time is None else unit.cycle_time
        numbers = np.column_stack(
            [unit.length_deg, T, *(unit.scores(variant) for variant in Variant)]
        ).astype(float)
        rows = repr(numbers.tolist())[2:-2].split("], [") if count else []
        q0, q_m = (
            [" ".join(row) for row in np.char.mod("%.12g", Q).tolist()] for Q in (unit.q0, unit.q_m)
        )
        head = f"{unit.task},{float(unit.R)!r},"
        for i in range(count):
            cells = rows[i].replace(", ", ",").replace("-inf", "").replace("inf", "")
            cells = cells.replace("nan", "")
            lines.append(f"{head}{i},{_csv_cell(unit.status[i])},{cells},{q0[i]},{q_m[i]}")
    return "\r\n".join(lines) + "\r\n"


def _csv_cell(text: str) -> str:
    """A text cell, quoted as the csv module's minimal quoting does."""
    if any(c in text for c in ',"\r\n'):
        return '"' + text.replace('"', '""') + '"'
    return text


def optimizer_rows(units: Sequence[UnitResult]) -> list[dict]:
    """Optimised entry against the best sampled one, per unit."""
    rows = []
    for unit in units:
        best = float(np.nanmin(np.where(unit.converged, unit.length_deg, np.nan)))
        rows.append(
            {
                "task": unit.task,
                "R": unit.R,
                "best_sampled_deg": best,
                "optimized_deg": unit.optimized_length_deg,
                "ratio": unit.optimized_length_deg / best,
                "optimize_seconds": unit.optimize_seconds,
                "solve_all_seconds": float(np.sum(unit.solve_seconds)),
            }
        )
    return rows


def _fmt(value: float | None, digits: int = 3) -> str:
    return "n/a" if value is None or not np.isfinite(value) else f"{value:.{digits}f}"


def write_outputs(
    units: Sequence[UnitResult],
    out_dir: str | Path,
    command: str = "",
    top_k: Sequence[int] = (1, 5),
    tasks: Mapping[int, StudyTask] | None = None,
    failed: Mapping[str, str] | None = None,
    processes: int = 1,
    executor: Executor | None = None,
) -> Path:
    """Write every output of the study into ``out_dir``; returns the report's path.

    ``tasks`` maps the numbers of custom tasks (from 100 on) to their :class:`CustomTask`;
    the paper's tasks are known already. ``failed`` maps the keys of units that failed to
    their error; they are listed in the summary and named at the top of the report.
    ``processes``: worker processes that draw the figures (1: in this process), or
    ``executor``: a local pool that draws them (the sweep's own, its workers warm).
    """
    failed = dict(failed or {})
    tasks = {**PAPER_TASKS, **(tasks or {})}
    out_dir = Path(out_dir)
    figures = out_dir / "figures"
    study_units = [u for u in units if is_correlation_task(u.task)]
    corr = [c for u in study_units for c in correlations(u)]
    table1 = sorted((table1_row(u) for u in units if u.task == 0), key=lambda r: r.R)
    figure_names: dict[int, list[str]] = {}
    drawings: list[tuple[str, tuple[Any, ...], dict[str, Any]]] = []
    for task in sorted({u.task for u in study_units}):
        task_units = [u for u in study_units if u.task == task]
        title = tasks[task].heading
        task_corr = [c for c in corr if c.task == task]
        middle = float(np.median([u.R for u in task_units]))
        scatter = min(task_units, key=lambda u: abs(u.R - SCATTER_R.get(task, middle)))
        arm = tasks[task].spec.build()
        loop = tasks[task].loop(scatter.R, arm)
        loop_points = loop.point(np.linspace(0, loop.s_max, 200))
        paths = [
            figures / f"task{task}_{kind}.png" for kind in ("coefficients", "scatter", "postures")
        ]
        drawings += [
            ("plot_coefficients", (task_corr, task, paths[0]), {"title": title}),
            ("plot_scatter", (scatter, paths[1]), {}),
            ("plot_postures", (arm, scatter, loop_points, paths[2]), {}),
        ]
        figure_names[task] = [path.name for path in paths]
    if table1:
        drawings.append(("plot_table1", (table1, PAPER_TABLE1, figures / "table1.png"), {}))
    # the figures are drawn by the workers while this process writes the rest
    figures_drawn = _Figures(drawings, processes, executor)
    try:
        text = _write_rest(units, study_units, corr, table1, figure_names, out_dir, command,
                           top_k, tasks, failed)  # fmt: skip
        figures_drawn.wait()  # the report names them: they are written before it
    except BaseException:
        figures_drawn.cancel()
        raise
    return write_text_atomic(out_dir / "report.md", text)


def _write_rest(
    units: Sequence[UnitResult],
    study_units: Sequence[UnitResult],
    corr: Sequence[Correlation],
    table1: list[Table1Row],
    figure_names: dict[int, list[str]],
    out_dir: Path,
    command: str,
    top_k: Sequence[int],
    tasks: Mapping[int, StudyTask],
    failed: Mapping[str, str],
) -> str:
    """Write candidates.csv and summary.json; the report's text."""
    write_text_atomic(out_dir / "candidates.csv", candidates_csv(units))
    regret = [r for u in study_units for r in regrets(u, top_k)]
    claims = check_claims(corr)
    regret_rules = regret_summary(regret)
    optimizer = optimizer_rows(study_units)
    timed_units = [u for u in units if u.cycle_time is not None]
    time_corr = [c for u in timed_units for c in time_correlations(u)]
    time_regret = [r for u in timed_units for r in time_regrets(u, top_k)]
    timing_record = (
        {"time_correlations": [c.as_dict() for c in time_corr],
         "time_regret": [r.as_dict() for r in time_regret]}
        if timed_units else {}
    )  # fmt: skip
    write_json_atomic(
        out_dir / "summary.json",
        {
            "tasks": {
                str(n): {"title": t.title, "R": list(t.r_values)}
                for n, t in sorted(tasks.items())
                if any(u.task == n for u in units)
            },
            "correlations": [c.as_dict() for c in corr],
            "regret": [r.as_dict() for r in regret],
            "regret_rules": regret_rules,
            "cost_method": _cost_methods(units),
            "failed_units": failed,
            "optimizer": optimizer,
            "table1": {
                "ours": [r.as_dict() for r in table1],
                "paper": {
                    str(k): dict(zip(("entries", "min", "max", "mean", "std"), v, strict=True))
                    for k, v in PAPER_TABLE1.items()
                },
            },
            "claims": claims,
            **timing_record,
        },
    )
    text = _report(
        units, corr, table1, claims, regret_rules, optimizer, figure_names, command, tasks,
        failed,
    )  # fmt: skip
    text += "\n".join(_timing_section(timed_units, time_corr, time_regret, tasks))
    return text


def _draw(drawing: tuple[str, tuple[Any, ...], dict[str, Any]]) -> Path:
    """Draw one figure: ``(name of the plots function, its arguments, its keywords)``."""
    from .plots import draw  # matplotlib is imported by the workers that draw, only

    return draw(*drawing)


class _Figures:
    """Figures being drawn: :meth:`wait` gives their paths, :meth:`cancel` drops the rest."""

    def __init__(
        self,
        drawings: Sequence[tuple[str, tuple[Any, ...], dict[str, Any]]],
        processes: int,
        executor: Executor | None,
    ) -> None:
        self.drawings = list(drawings)
        self.pool = None
        self.futures: list[Future[Path]] = []
        if executor is None and (processes <= 1 or len(drawings) < 2):
            return  # drawn here, by wait()
        self.pool = None if executor is not None else worker_pool(min(processes, len(drawings)))
        runner = executor or self.pool
        assert runner is not None
        self.futures = [runner.submit(_draw, d) for d in drawings]

    def wait(self) -> list[Path]:
        if not self.futures:
            return [_draw(d) for d in self.drawings]
        try:
            return [future.result() for future in self.futures]
        finally:
            self.cancel()

    def cancel(self) -> None:
        for future in self.futures:
            future.cancel()
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)
            self.pool = None


def _report(
    units: Sequence[UnitResult],
    corr: Sequence[Correlation],
    table1: list[Table1Row],
    claims: list[dict[str, Any]],
    regret_rules: list[dict[str, Any]],
    optimizer: list[dict[str, Any]],
    figure_names: dict[int, list[str]],
    command: str,
    tasks: Mapping[int, StudyTask],
    failed: Mapping[str, str],
) -> str:
    numbers = sorted({u.task for u in units})
    custom = [tasks[n] for n in numbers if n in tasks and not tasks[n].paper]
    if custom and len(custom) == len(numbers):  # another arm than the paper's: name it
        studied = "; ".join(t.title for t in custom)
        lines = [f"# rik_pin study of {studied}: correlation of Q-loop length with fast scores"]
    else:
        lines = ["# rik_pin study: correlation of Q-loop length with fast scores"]
    lines.append("")
    if failed:
        lines += [
            f"**{len(failed)} units failed and are left out of every table below** (re-run the "
            "same command to retry them):",
            "",
            *(f"- `{key}`: {error}" for key, error in sorted(failed.items())),
            "",
        ]
    if command:
        lines += [f"Produced by `{command}`.", ""]
    lines += [
        f"{len(units)} units (task, R), {loop_counts(units)}. Scores: e1 = 1/d_max, "
        "e2 = 1/d_min, e3 = 1/(d1...dm), e4 = ||J# b|| (weighted over "
        "the loop's run directions by arc length), L_hat = integral ||J#(q) x'(s)|| ds; "
        "'q0' at the entry, '0+m' the mean with the value at q_m (first band step). Coefficients "
        "are over converged loops.",
        "",
    ]
    if table1:
        lines += [
            "## Table 1: pend5, line of length 2 along +y from (R, 0.1)",
            "",
            "| R [m] | entries (ours / paper) | min [deg] | max [deg] | mean [deg] | std [deg] "
            "| converged |",
            "|---|---|---|---|---|---|---|",
        ]
        for row in table1:
            paper = PAPER_TABLE1.get(row.R)
            p = paper or (float("nan"),) * 5
            lines.append(
                f"| {row.R:g} | {row.entries} / {p[0]} | {row.min:.1f} / {p[1]} | "
                f"{row.max:.1f} / {p[2]} | {row.mean:.1f} / {p[3]} | {row.std:.1f} / {p[4]} | "
                f"{row.converged} |"
            )
        lines += ["", "![Table 1](figures/table1.png)", ""]
    if claims:  # the paper's tasks only: another arm is not judged by the paper's claims
        lines += [
            "## The paper's claims against our numbers",
            "",
            "| task | claim | our numbers | verdict |",
            "|---|---|---|---|",
        ]
        for c in claims:
            values = "; ".join(f"{k} = {v}" for k, v in c["numbers"].items())
            verdict = "supported" if c["supported"] else "**not supported**"
            lines.append(f"| {c['task']} | {c['claim']} | {values} | {verdict} |")
        lines.append("")
    for task, names in sorted(figure_names.items()):
        lines += [f"## {tasks[task].heading}", ""]
        rows = sorted(by(corr, task=task, score="e4"), key=lambda r: (r.R, r.variant))
        lines += [
            "| R [m] | loops | PCC e4 q0 | SRCC e4 q0 | PCC e4 0+m | SRCC e4 0+m | PCC L_hat 0+m | "
            "PCC L_hat band | SRCC L_hat band | PCC e1 q0 | PCC e2 q0 | PCC e3 q0 |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for R in sorted({r.R for r in rows}):
            get = {(r.score, r.variant): r for r in by(corr, task=task, R=R)}
            lines.append(
                f"| {R:g} | {get[('e4', 'q0')].count} | {_fmt(get[('e4', 'q0')].pearson)} | "
                f"{_fmt(get[('e4', 'q0')].spearman)} | {_fmt(get[('e4', '0m')].pearson)} | "
                f"{_fmt(get[('e4', '0m')].spearman)} | {_fmt(get[('lhat', '0m')].pearson)} | "
                f"{_fmt(get[('lhat', 'band')].pearson)} | {_fmt(get[('lhat', 'band')].spearman)} | "
                f"{_fmt(get[('e1', 'q0')].pearson)} | {_fmt(get[('e2', 'q0')].pearson)} | "
                f"{_fmt(get[('e3', 'q0')].pearson)} |"
            )
        lines.append("")
        lines += [f"![{tasks[task].label} {name}](figures/{name})" for name in names]
        lines.append("")
    lines += _regret_section(units, regret_rules, tasks)
    if optimizer:
        lines += [
            "## Optimising the score over the self-motion manifold",
            "",
            "SLSQP minimises L_hat (band variant) subject to k(q) = x(0) from the 3 "
            "best-scored candidates; the loop is then solved from the optimum. Time is the "
            "optimisation and that one solve, against solving every candidate.",
            "",
            "| task | units | optimum no longer than best sampled | worst L(opt)/L(best) | "
            "median L(opt)/L(best) | median time opt / solve-all |",
            "|---|---|---|---|---|---|",
        ]
        for task in sorted({r["task"] for r in optimizer}):
            mine = [r for r in optimizer if r["task"] == task]
            ratios = np.array([r["ratio"] for r in mine])
            times = [r["optimize_seconds"] / r["solve_all_seconds"] for r in mine]
            lines.append(
                f"| {_label(task, tasks)} | {len(mine)} | {int(np.sum(ratios <= 1 + 1e-9))} | "
                f"{_fmt(float(np.nanmax(ratios)))} | {_fmt(float(np.nanmedian(ratios)))} | "
                f"{_fmt(float(np.median(times)))} |"
            )
        lines.append("")
    return "\n".join(lines) + "\n"


def _label(task: int, tasks: Mapping[int, StudyTask]) -> str:
    """A task's short name in a table cell (``task 1``, ``ur5 rectangle``)."""
    return tasks[task].label if task in tasks else f"task {task}"


def loop_counts(units: Sequence[UnitResult]) -> str:
    """What was solved and what was not, the entries rejected counted apart.

    E.g. ``600 entries: 440 loops solved, 402 converged and collision-free, 160 entries
    rejected by the collision pre-check (not solved)``.

    An entry rejected before solving (by the collision pre-check at q0 and q_m, or as off
    the loop) is counted as an entry, never as a solved loop; with collision checks,
    converged loops are the collision-free ones.
    """
    entries = sum(len(u.q0) for u in units)
    solved = sum(int(u.solved.sum()) for u in units)
    converged = sum(int(u.converged.sum()) for u in units)
    prechecked = sum(int(u.prechecked.sum()) for u in units)
    other = entries - solved - prechecked
    checked = any(u.collided.any() for u in units)
    text = (
        f"{entries} entries: {solved} loops solved, {converged} converged"
        f"{' and collision-free' if checked else ''}"
    )
    if prechecked:
        text += f", {prechecked} entries rejected by the collision pre-check (not solved)"
    if other:
        text += f", {other} entries rejected before solving (not solved)"
    return text


def _cost_methods(units: Sequence[UnitResult]) -> str:
    """How the units measured their seconds (each method with its count if they differ)."""
    methods = [u.cost_method for u in units]
    names = sorted(set(methods))
    if len(names) <= 1:
        return names[0] if names else "(no units)"
    return "; ".join(f"{methods.count(m)} units: {m}" for m in names)


def _regret_section(
    units: Sequence[UnitResult],
    regret_rules: list[dict[str, Any]],
    tasks: Mapping[int, StudyTask] | None = None,
) -> list[str]:
    """The regret table of the report, or nothing when no task has a correlation study."""
    lines: list[str] = []
    if not regret_rules:
        return lines
    lines += [
        "## Choosing the entry by score: regret",
        "",
        "Variants: 'q0' scores the entry alone; '0+m' averages with q_m, the first band step "
        "(the paper's); 'band' (ours) averages over q0, q1, q_m and q2, the nodes of a coarse "
        "three-step band: q_m at the loop point farthest from x(0), then q1 and q2 at the "
        "half-way points of the two halves, each one batched Newton run from the midpoint of "
        "its neighbours, as the band's own next steps would be.",
        "",
        "Regret = L(shortest of the k best-scored candidates) / L(shortest of all candidates); "
        "time ratio = (scoring every candidate + solving the k) / (solving every candidate). "
        "Worst case over every R of each task.",
        "",
        f"Cost side measured as: {_cost_methods(units)}.",
        "",
    ]
    regret_tasks = sorted({t for rule in regret_rules for t in rule["per_task"]})
    lines += [
        "| score | variant | k | "
        + " | ".join(f"{_label(t, tasks or {})} max regret" for t in regret_tasks)
        + " | worst regret | worst time ratio |",
        "|---" * (5 + len(regret_tasks)) + "|",
    ]
    for rule in regret_rules:
        cells = " | ".join(_fmt(rule["per_task"][t]["max_regret"]) for t in regret_tasks)
        lines.append(
            f"| {rule['score']} | {Variant(rule['variant']).label} | {rule['k']} | "
            f"{cells} | {_fmt(rule['max_regret'])} | {_fmt(rule['max_time_ratio'])} |"
        )
    lines.append("")
    good = [r for r in regret_rules if r["max_regret"] <= 1.02 and r["max_time_ratio"] <= 0.05]
    if good:
        rule_names = ", ".join(f"{r['score']} {r['variant']} k={r['k']}" for r in good)
        lines += [
            "Rules within 2% of the best on every task at no more than 1/20 of the time: "
            f"{rule_names}.",
            "",
        ]
    else:
        best = min(regret_rules, key=lambda r: r["max_regret"])
        lines += [
            "**No rule meets the target** (within 2% of the best on every task at 1/20 of the "
            f"time). The rule with the smallest worst-case regret is {best['score']} "
            f"{best['variant']} k={best['k']}: worst regret {best['max_regret']:.3f}, worst time "
            f"ratio {best['max_time_ratio']:.3f}.",
            "",
        ]
    return lines


def _timing_section(
    units: Sequence[UnitResult],
    corr: Sequence[TimeCorrelation],
    regret: Sequence[TimeRegret],
    tasks: Mapping[int, StudyTask] | None = None,
) -> list[str]:
    """Cycle time against L and the scores, and the regret in seconds (nothing if untimed)."""
    if not units:
        return []
    lines = [
        "## Cycle time: the fastest entry, and what choosing by score costs in seconds",
        "",
        "T is the time-optimal cycle (TOPP-RA in the native core, within the URDF's velocity "
        "limits and the default acceleration limits) of the C²-periodic spline through each "
        "loop. PCC and "
        "SRCC of T with L and with each score's band variant; regret = T(fastest of the k "
        "chosen) - T(fastest of all) [s], the k chosen by score, or by L after solving every "
        "loop.",
        "",
        "| task | R [m] | timed | T min [s] | T max [s] | PCC T-L | SRCC T-L | PCC T-L_hat band "
        "| PCC T-e4 band | shortest L is fastest T | regret by L, k=1 [s] "
        "| regret by L_hat band, k=1 [s] |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for unit in units:
        assert unit.cycle_time is not None
        get = {(c.against, c.variant): c for c in corr if c.task == unit.task and c.R == unit.R}
        reg = {
            (r.chooser, r.variant, r.k): r for r in regret if r.task == unit.task and r.R == unit.R
        }
        T = np.where(unit.converged, unit.cycle_time, np.nan)
        if not np.isfinite(T).any():
            continue
        L = np.where(unit.converged & np.isfinite(T), unit.length_deg, np.nan)
        same = int(np.nanargmin(L)) == int(np.nanargmin(T))
        length = get[(LENGTH, "")]
        by_length = reg.get((LENGTH, "", 1))
        by_score = reg.get(("lhat", "band", 1))
        lines.append(
            f"| {_label(unit.task, tasks or {})} | {unit.R:g} | {int(np.isfinite(T).sum())} | "
            f"{np.nanmin(T):.3f} | "
            f"{np.nanmax(T):.3f} | {_fmt(length.pearson)} | {_fmt(length.spearman)} | "
            f"{_fmt(get[('lhat', 'band')].pearson)} | {_fmt(get[('e4', 'band')].pearson)} | "
            f"{'yes' if same else 'no'} | {_fmt(by_length.seconds if by_length else None)} | "
            f"{_fmt(by_score.seconds if by_score else None)} |"
        )
    lines.append("")
    return lines
