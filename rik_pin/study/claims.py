"""The paper's claims checked against the study's numbers, and the regret of each rule."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from .statistics import Correlation, Regret, pearson_spearman

#: The paper's tasks with a correlation study (Table 1, number 0, has none).
PAPER_CORRELATION_TASKS = (1, 2, 3, 4, 5)


def is_correlation_task(number: int) -> bool:
    """Whether a task's units enter the correlation study (the paper's 1..5, custom ones)."""
    return number in PAPER_CORRELATION_TASKS or number >= 100


def by(rows: Iterable[Any], **match: Any) -> list[Any]:
    """The rows whose fields equal ``match``."""
    return [r for r in rows if all(getattr(r, k) == v for k, v in match.items())]


def _median(values: Iterable[float]) -> float:
    values = np.array([v for v in values if np.isfinite(v)])
    return float(np.median(values)) if len(values) else float("nan")


def _pearson_by_r(
    rows: Sequence[Correlation], score: str, variant: str
) -> tuple[np.ndarray, np.ndarray]:
    """(R values, Pearson coefficients) of one score and variant, in increasing R."""
    pairs = sorted((r.R, r.pearson) for r in by(rows, score=score, variant=variant))
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


def check_claims(rows: Sequence[Correlation]) -> list[dict[str, Any]]:
    """The paper's claims, each with our numbers beside it and a verdict.

    Only the paper's tasks (1 to 5) are judged: the claims are about its arms and loops, so
    a study of another arm (a custom task, number 100 on) has none.
    """
    claims = []
    for task in sorted({r.task for r in rows if r.task in PAPER_CORRELATION_TASKS}):
        task_rows = by(rows, task=task)
        if not task_rows:
            continue
        general = {
            s: _median(abs(r.pearson) for r in by(task_rows, score=s, variant="q0"))
            for s in ("e1", "e2", "e3")
        }
        claims.append(
            {
                "task": task,
                "claim": "e1, e2, e3 at q0 correlate weakly with L "
                "(median abs(PCC) over R below 0.4)",
                "numbers": {f"median abs(PCC) {s}": round(v, 3) for s, v in general.items()},
                "supported": bool(all(v < 0.4 for v in general.values())),
            }
        )
        R, p0 = _pearson_by_r(task_rows, "e4", "q0")
        pm = _pearson_by_r(task_rows, "e4", "0m")[1]
        claims.append(
            {
                "task": task,
                "claim": "e4 correlates strongly and positively with L "
                "(median PCC over R at least 0.7)",
                "numbers": {
                    "median PCC e4 q0": round(_median(p0), 3),
                    "median PCC e4 0+m": round(_median(pm), 3),
                },
                "supported": bool(_median(p0) >= 0.7),
            }
        )
        trend = pearson_spearman(R, p0)[1] if len(R) > 2 and np.ptp(p0) > 0 else float("nan")
        claims.append(
            {
                "task": task,
                "claim": "the e4 coefficient approaches +1 as R shrinks "
                "(PCC at the smallest R at least "
                "0.9, and falling with R)",
                "numbers": {
                    f"PCC e4 q0 at R = {R[0]:g}": round(float(p0[0]), 3),
                    f"PCC e4 q0 at R = {R[-1]:g}": round(float(p0[-1]), 3),
                    "SRCC(R, PCC)": round(trend, 3),
                },
                "supported": bool(p0[0] >= 0.9 and trend < 0),
            }
        )
        gain = pm - p0
        claims.append(
            {
                "task": task,
                "claim": "adding q_m (0+m) strengthens the e4 correlation",
                "numbers": {
                    "mean PCC gain": round(float(np.nanmean(gain)), 3),
                    "share of R where 0+m >= q0": round(float(np.mean(gain >= -1e-9)), 3),
                },
                "supported": bool(np.nanmean(gain) > 0 and np.mean(gain >= -1e-9) >= 0.5),
            }
        )
        band = _pearson_by_r(task_rows, "lhat", "band")[1]
        zero_m = _pearson_by_r(task_rows, "lhat", "0m")[1]
        if len(band):
            claims.append(
                {
                    "task": task,
                    "claim": "(ours, beyond the paper) averaging L_hat over the coarse band "
                    "q0, q1, q_m, q2 correlates more strongly than 0+m",
                    "numbers": {
                        "median PCC L_hat band": round(_median(band), 3),
                        "median PCC L_hat 0+m": round(_median(zero_m), 3),
                        "worst PCC L_hat band": round(float(np.nanmin(band)), 3),
                    },
                    "supported": bool(_median(band) > _median(zero_m)),
                }
            )
    return claims


def regret_summary(rows: Sequence[Regret]) -> list[dict[str, Any]]:
    """Per rule (score, variant, k): worst regret and worst time ratio per task and overall."""
    grouped: defaultdict[tuple[str, str, int], list[Regret]] = defaultdict(list)
    for r in rows:
        grouped[(r.score, r.variant, r.k)].append(r)
    out = []
    for (score, variant, k), items in sorted(grouped.items()):
        per_task = {}
        for task in sorted({r.task for r in items}):
            mine = [r for r in items if r.task == task]
            per_task[task] = {
                "max_regret": max(r.regret for r in mine),
                "median_regret": float(np.median([r.regret for r in mine])),
                "max_time_ratio": max(r.time_ratio for r in mine),
            }
        out.append(
            {
                "score": score,
                "variant": variant,
                "k": k,
                "per_task": per_task,
                "max_regret": max(r.regret for r in items),
                "max_time_ratio": max(r.time_ratio for r in items),
                "median_time_ratio": float(np.median([r.time_ratio for r in items])),
            }
        )
    return out
