"""Choosing entries by score inside a job: the best k by an independent ranking, the loops
they give against solving every entry, and the collision pre-check before the choice."""

import numpy as np
import pytest

from conftest import ROOT
from rik_pin.collision import CollisionSpec
from rik_pin.job import Choice, GivenEntries, SampledEntries, SolveJob, run_job
from rik_pin.kinematics import ArmSpec
from rik_pin.loops import LoopKind, LoopSpec
from rik_pin.scores import entry_scores
from rik_pin.solver import BandOptions, pendulum_grid, solve


@pytest.fixture(scope="module")
def grid_job(pend5):
    spec = LoopSpec(LoopKind.LINE, start=(3.5, 0.1), delta=(0.0, 0.6))
    Q = pendulum_grid(pend5, np.array([3.5, 0.1]), 45.0)
    return pend5, spec, Q


def test_select_solves_the_best_k_of_an_independent_ranking(grid_job):
    arm, spec, Q = grid_job
    job = SolveJob(ArmSpec(robot="pend5"), spec, entries=GivenEntries(Q), timing=None,
                   choice=Choice.selecting("lhat", 4, "0m"))  # fmt: skip
    result = run_job(job)
    loop = spec.build()
    values = entry_scores(arm, loop, Q, "0m").column("lhat", "0m")
    best = sorted(range(len(Q)), key=lambda i: (values[i], i))[:4]
    assert sorted(result.entry_index.tolist()) == sorted(best)
    for entry, candidate in zip(result.entry_index, result.candidates, strict=True):
        alone = solve(arm, loop, Q[entry])
        assert candidate.status is alone.status
        assert candidate.length_rad == pytest.approx(alone.length_rad, rel=1e-9)


def test_choosing_by_0m_lhat_lands_near_the_best_of_all(grid_job):
    arm, spec, Q = grid_job
    loop = spec.build()
    job = SolveJob(ArmSpec(robot="pend5"), spec, entries=GivenEntries(Q), timing=None,
                   choice=Choice.selecting("lhat", 3, "0m"))  # fmt: skip
    chosen = run_job(job).best()
    best = min(r.length_rad for r in (solve(arm, loop, q) for q in Q) if r.converged)
    assert chosen.length_rad <= 1.05 * best


def test_no_converged_selection_has_no_best_loop(grid_job):
    _, spec, Q = grid_job
    job = SolveJob(ArmSpec(robot="pend5"), spec, entries=GivenEntries(Q), timing=None,
                   band=BandOptions(max_nodes=3), choice=Choice.selecting("e2", 2))  # fmt: skip
    result = run_job(job)
    assert len(result.candidates) == 2 and result.shortest is None and len(result.order) == 0
    with pytest.raises(Exception, match="no loop of this result converged"):
        result.best()


def test_selection_with_collision_checks_skips_colliding_entries():
    spec = CollisionSpec(obstacles=str(ROOT / "examples" / "table.yaml"))
    common = {"arm": ArmSpec(robot="panda"), "timing": None}
    entries = SampledEntries(24, seed=0)
    plain = run_job(SolveJob(**common, entries=entries, choice=Choice.selecting("lhat", 24, "0m")))
    checked = run_job(
        SolveJob(
            **common, entries=entries, choice=Choice.selecting("lhat", 24, "0m"), collisions=spec
        )  # fmt: skip
    )
    assert checked.precheck is not None and checked.precheck.rejected > 0
    dropped = set(np.flatnonzero(checked.precheck.colliding).tolist())
    for entry, loop, check in zip(
        checked.entry_index, checked.candidates, checked.checks, strict=True
    ):
        if entry in dropped:  # rejected before solving, kept at its index
            assert loop.status.value == "collision" and "pre-check" in loop.message
            assert check is None
        elif loop.converged:
            assert check is not None and not check.collides
    assert sorted(checked.entry_index.tolist()) == list(range(24))
    best = checked.best()
    assert best.converged
    assert plain.best().length_rad <= best.length_rad


def test_an_optimum_that_collides_is_kept_as_candidate_0_and_not_solved(monkeypatch):
    import rik_pin.job.run as run_module
    from rik_pin.scores import OptimizedEntry
    from rik_pin.solver import StopReason

    spec = CollisionSpec(obstacles=str(ROOT / "examples" / "table.yaml"))
    entries = SampledEntries(24, seed=0)
    common = {"arm": ArmSpec(robot="panda"), "timing": None, "collisions": spec}
    plain = run_job(SolveJob(**common, entries=entries))
    assert plain.precheck is not None
    bad = int(np.flatnonzero(plain.precheck.colliding)[0])
    q_bad = plain.entries[bad]

    def colliding_optimum(arm, loop, starts, *args, **kwargs):
        return OptimizedEntry(q_bad, 0.0, np.zeros(len(starts)), starts, True, "forced", 0.0)

    monkeypatch.setattr(run_module, "optimize_entry", colliding_optimum)
    result = run_job(SolveJob(**common, entries=entries, choice=Choice.optimizing("lhat")))
    assert result.entry_index[0] == -1
    first = result.candidates[0]
    assert first.status is StopReason.COLLISION and "pre-check" in first.message
    assert first.node_count == 2  # never solved
    assert any("optimised entry collides" in note for note in result.notes)
