"""Study layer: the paper's correlation study, Table 1, studies of any arm, their report."""

from .claims import check_claims, regret_summary
from .report import write_outputs
from .runner import (
    SCATTER_R,
    StudyOptions,
    UnitResult,
    load_unit,
    run_sweep,
    run_unit,
    study_entries,
    study_units,
    task_number,
    unit_key,
)
from .statistics import Correlation, Regret, Table1Row, correlations, regrets, table1_row
from .tasks import (
    DEFAULT_TASKS,
    DEFAULT_TOOL_LOOP,
    PAPER_TABLE1,
    PAPER_TASKS,
    CustomTask,
    PaperTask,
    StudyTask,
    all_tasks,
    default_loop,
    paper_task,
    resolve_task,
)

__all__ = [
    "Correlation",
    "CustomTask",
    "DEFAULT_TASKS",
    "DEFAULT_TOOL_LOOP",
    "PAPER_TABLE1",
    "PAPER_TASKS",
    "PaperTask",
    "Regret",
    "SCATTER_R",
    "StudyOptions",
    "StudyTask",
    "Table1Row",
    "UnitResult",
    "all_tasks",
    "check_claims",
    "correlations",
    "default_loop",
    "load_unit",
    "paper_task",
    "regret_summary",
    "regrets",
    "resolve_task",
    "run_sweep",
    "run_unit",
    "study_entries",
    "study_units",
    "table1_row",
    "task_number",
    "unit_key",
    "write_outputs",
]
