"""run_job on real arms, checked independently: every candidate starts at its entry, converged
loops close and track the X-loop within tolerance (Pinocchio FK on the band's own grid and
on a finer one), the same job gives the same result, selection and optimisation follow the
scores, cycle times are those of time_loop with the job's options, the collision pre-check
and checks are where the policies say, and bad input fails before any solving."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from rik_pin.errors import DimensionError, OffLoopConfigurationError, UnreachableTargetError
from rik_pin.job import (
    OPTIMUM,
    Choice,
    GivenEntries,
    JobResult,
    prepare_job,
    retime,
    run_job,
)
from rik_pin.job import run as run_module
from rik_pin.kinematics import TaskMapKind
from rik_pin.loops import LoopKind, LoopSpec
from rik_pin.scores import entry_scores
from rik_pin.scores import variants as variants_module
from rik_pin.solver import StopReason, SweepInterrupted
from rik_pin.timing import time_loop

from .conftest import PANDA_JOB, PEND5_JOB

NEWTON = PEND5_JOB.band.newton.tolerance  # 1e-10 m


def tip_xy(arm, q: np.ndarray) -> np.ndarray:
    """k(q) of an xy arm straight from Pinocchio."""
    data = arm.model.createData()
    pin.framesForwardKinematics(arm.model, data, q)
    return data.oMf[arm.frame_id].translation[:2].copy()


def band_errors(arm, loop, band, qloop, finer: int = 1) -> np.ndarray:
    """||x(s) - k(L_cont(s))|| on the band's grid (max(points_per_segment,
    ceil(resolution * ds / s_max)) equal steps per segment), ``finer`` times denser."""
    errors = []
    for k in range(qloop.node_count - 1):
        s_a, s_b = qloop.s[k], qloop.s[k + 1]
        share = int(np.ceil(band.resolution * (s_b - s_a) / loop.s_max))
        points = max(band.points_per_segment, share)
        for t in np.linspace(0.0, 1.0, finer * points + 1):
            q = pin.interpolate(arm.model, qloop.q[k], qloop.q[k + 1], float(t))
            x = loop.point(np.array([s_a + t * (s_b - s_a)]))[0]
            errors.append(np.linalg.norm(tip_xy(arm, q) - x))
    return np.array(errors)


def score_key(values: np.ndarray, i: int) -> tuple:
    """Lower first, NaN last, ties by index (Python compares no NaN, so it gets its own rank)."""
    nan = bool(np.isnan(values[i]))
    return (nan, 0.0 if nan else float(values[i]), i)


@pytest.fixture(scope="module")
def arm5(pend5):
    assert pend5.kind is TaskMapKind.XY
    return pend5


# --- every candidate ------------------------------------------------------------------------
def test_candidates_are_the_entries_in_order(plain):
    assert len(plain.entries) == 12 and plain.entries.shape == (12, 5)
    assert plain.entry_index.tolist() == list(range(12))  # no choice: every entry, in order
    assert not plain.interrupted and plain.precheck is None and plain.checks == ()


def test_every_candidate_starts_at_its_entry(arm5, plain, selected, collision, panda_arm):
    x0 = plain.loop.start
    for result, arm in ((plain, arm5), (selected, arm5), (collision, panda_arm)):
        for i, candidate in enumerate(result.candidates):
            entry = result.entries[result.entry_index[i]]
            if np.max(np.abs(candidate.q0 - entry)) > 1e-9:  # polished: still on x(0)
                assert np.linalg.norm(arm.residual(candidate.q0, result.loop.start)) < 1e-8
    # the sampled pend5 entries lie on x(0)
    for q in plain.entries:
        assert np.linalg.norm(tip_xy(arm5, q) - x0) < 1e-8


def test_converged_loops_close_and_track_within_tolerance(arm5, plain):
    tolerance = PEND5_JOB.band.tolerance
    assert plain.converged  # the test needs some
    for i in plain.converged:
        loop = plain.candidates[i]
        np.testing.assert_array_equal(loop.q[0], loop.q[-1])
        assert loop.s[0] == 0.0 and loop.s[-1] == pytest.approx(plain.loop.s_max, rel=1e-12)
        assert np.all(np.diff(loop.s) > 0)
        np.testing.assert_allclose(loop.x, plain.loop.point(loop.s), atol=1e-12)
        on_grid = band_errors(arm5, plain.loop, PEND5_JOB.band, loop)
        # max_error is the certified bound (Tracking.BOUND, the default): within the
        # tolerance, and above the error on the grid rule's grid and on one 4 times finer
        assert loop.max_error <= tolerance
        finer = band_errors(arm5, plain.loop, PEND5_JOB.band, loop, finer=4)
        assert max(on_grid.max(), finer.max()) <= loop.max_error * (1 + 1e-12)
        assert finer.max() >= 0.5 * loop.max_error  # a bound, not a vacuous one
        # L is the path length of the nodes
        steps = zip(loop.q[:-1], loop.q[1:], strict=True)
        length = sum(np.linalg.norm(pin.difference(arm5.model, a, b)) for a, b in steps)
        assert loop.length_rad == pytest.approx(length, rel=1e-9)


def test_the_same_job_gives_the_same_result(plain):
    again = run_job(PEND5_JOB)
    assert again == plain and hash(again) == hash(plain)
    np.testing.assert_array_equal(again.cycle_times, plain.cycle_times)


def test_a_prepared_job_gives_the_same_result(untimed):
    setup = prepare_job(untimed.job)
    assert run_job(setup) == untimed


# --- the order -----------------------------------------------------------------------------
def test_order_is_the_converged_by_length(plain, collision):
    for result in (plain, collision):
        converged = result.converged
        expected = sorted(converged, key=lambda i: (result.candidates[i].length_rad, i))
        assert result.order.tolist() == expected
        assert result.best() is result.candidates[expected[0]]


# --- choice ----------------------------------------------------------------------------------
def test_select_solves_the_three_best_by_lhat(arm5, plain, selected):
    np.testing.assert_array_equal(selected.entries, plain.entries)  # same draw
    scores = entry_scores(arm5, selected.loop, selected.entries, "band", PEND5_JOB.band)
    lhat = scores.column("lhat", "band")
    assert np.all(np.isfinite(lhat))
    best = sorted(range(12), key=lambda i: score_key(lhat, i))[:3]
    assert selected.entry_index.tolist() == sorted(best)  # kept in entry order
    assert selected.ranking is not None and selected.ranking[:3].tolist() == best
    assert sorted(selected.ranking.tolist()) == list(range(12))  # every entry scored
    for i, entry in enumerate(selected.entry_index):
        # the same loops as in the full job: the choice changes which, not how
        assert selected.candidates[i] == plain.candidates[entry]
    assert selected.scores is not None and selected.scores.q0.shape == (12, 5)


def test_select_top_above_the_count_solves_all_with_a_note(untimed):
    job = replace(untimed.job, choice=Choice.selecting("e1", 50, "q0"))
    result = run_job(job)
    assert result.entry_index.tolist() == list(range(12))
    assert any("top 50 asked for, 12 entries drawn" in n for n in result.notes)
    assert result.candidates == untimed.candidates


def test_optimize_gives_the_optimum_first_on_the_manifold(arm5, optimised):
    assert optimised.entry_index.tolist() == [OPTIMUM]  # also=0: the optimum alone
    assert optimised.label(0) == "the optimum"
    optimum = optimised.optimum
    assert optimum is not None and optimum.success
    np.testing.assert_allclose(optimised.candidates[0].q0, optimum.q0, atol=1e-9)
    assert np.linalg.norm(tip_xy(arm5, optimum.q0) - optimised.loop.start) < 1e-8
    # started from the 3 entries best by L_hat
    assert optimised.ranking is not None
    np.testing.assert_array_equal(optimum.starts, optimised.entries[optimised.ranking[:3]])
    # the optimum is no worse than its best start
    assert optimum.score <= np.nanmin(optimum.start_scores) + 1e-12


def test_optimize_with_every_entry_besides(untimed):
    job = replace(untimed.job, choice=Choice.optimizing("lhat", also=None, variant="q0"))
    result = run_job(job)
    assert result.entry_index.tolist() == [OPTIMUM, *range(12)]
    assert result.candidates[1:] == untimed.candidates  # the entries' loops are the same


# --- timing ----------------------------------------------------------------------------------
def test_cycle_times_finite_exactly_for_converged_loops(plain, collision):
    for result in (plain, collision):
        converged = np.array([c.converged for c in result.candidates])
        timed = np.isfinite(result.cycle_times)
        untimed_converged = [i for i in np.flatnonzero(converged & ~timed)]
        for i in untimed_converged:  # a converged loop without T says why
            assert result.timing_messages[i]
        assert not np.any(timed & ~converged)
        assert np.all(timed[converged]) or untimed_converged
        assert all(m == "" for m, t in zip(result.timing_messages, timed, strict=True) if t)
    assert np.all(np.isfinite(plain.cycle_times))  # every pend5 loop is timed


def test_cycle_times_are_those_of_time_loop(arm5, plain):
    assert plain.timed and plain.job.timing is not None
    picks = {plain.shortest, plain.longest, plain.fastest, plain.slowest, 0}
    for i in sorted(p for p in picks if p is not None):
        timed = time_loop(arm5, plain.loop, plain.candidates[i], plain.job.timing, plain.job.band)
        assert plain.cycle_times[i] == pytest.approx(timed.duration, rel=1e-9)
        assert plain.cycles[i] is not None
        assert plain.cycles[i].duration == pytest.approx(timed.duration, rel=1e-9)


def test_retime_of_a_file_reproduces_the_cycle_times(arm5, plain, tmp_path):
    read = JobResult.read(plain.write(tmp_path / "r.npz"))
    assert read.candidate_times() is None  # the cycles are not in the file
    again = retime(read, arm5)
    np.testing.assert_allclose(again.cycle_times, plain.cycle_times, rtol=1e-9)
    assert again == plain
    assert again.candidate_times() is not None


def test_an_untimed_job_has_no_cycle_times(untimed):
    assert not untimed.timed and untimed.cycles == ()
    assert np.all(np.isnan(untimed.cycle_times)) and len(untimed.cycle_times) == 12
    assert untimed.fastest is None and untimed.slowest is None
    assert untimed.candidates == run_job(PEND5_JOB).candidates  # timing changes no loop


# --- collisions -----------------------------------------------------------------------------
def test_precheck_rejections_keep_their_entry(collision):
    precheck = collision.precheck
    assert precheck is not None and len(precheck.colliding) == 20
    assert precheck.rejected >= 1  # the scene rejects some entries (the test needs one)
    assert collision.entry_index.tolist() == list(range(20))  # rejected ones included
    for i, candidate in enumerate(collision.candidates):
        entry = int(collision.entry_index[i])
        if precheck.colliding[entry]:
            assert candidate.status is StopReason.COLLISION
            assert candidate.message.startswith("pre-check")
            assert collision.checks[i] is None
            assert np.isnan(collision.cycle_times[i])
        else:
            assert "pre-check" not in candidate.message


def test_converged_loops_were_checked_and_are_clear(collision):
    assert len(collision.checks) == len(collision.candidates)
    assert collision.converged
    for i in collision.converged:
        check = collision.checks[i]
        assert check is not None and not check.collides and check.min_distance > 0
    for i, candidate in enumerate(collision.candidates):
        check = collision.checks[i]
        if check is not None and check.collides:  # found along the loop: set aside
            assert candidate.status is StopReason.COLLISION
            assert i not in collision.order.tolist()
    assert collision.collision_model is not None


def test_select_with_collisions_takes_the_top_among_the_entries_that_pass(
    collision, panda_arm, monkeypatch
):
    """The choice ranks only entries that passed the pre-check; the rejected stay candidates;
    q_m is computed once, for the pre-check and the band scores together: by the one native
    scoring call, which the pre-check then reads."""
    calls = []
    for module in (run_module, variants_module):
        real = module.first_band_steps

        def counted(*args, real=real, **kwargs):
            calls.append(("first_band_steps", len(args[2])))
            return real(*args, **kwargs)

        monkeypatch.setattr(module, "first_band_steps", counted)
    native = variants_module.entry_scores_native

    def scored(*args, **kwargs):
        calls.append(("entry_scores_native", len(args[2]), args[3], args[6] is not None))
        return native(*args, **kwargs)

    monkeypatch.setattr(variants_module, "entry_scores_native", scored)
    job = replace(PANDA_JOB, choice=Choice.selecting("lhat", 3, "band"), timing=None)
    result = run_job(job)
    assert calls == [("entry_scores_native", 20, 2, False)]  # once, for every entry
    monkeypatch.undo()
    np.testing.assert_array_equal(result.entries, collision.entries)
    free = ~collision.precheck.colliding
    scores = entry_scores(panda_arm, result.loop, result.entries, "band", job.band)
    lhat = scores.column("lhat", "band")
    best = sorted(np.flatnonzero(free).tolist(), key=lambda i: score_key(lhat, i))[:3]
    rejected = np.flatnonzero(~free).tolist()
    assert result.entry_index.tolist() == sorted(best + rejected)
    assert result.ranking is not None and sorted(result.ranking.tolist()) == sorted(
        np.flatnonzero(free).tolist()
    )
    for i, entry in enumerate(result.entry_index):
        if entry in rejected:
            assert result.candidates[i].status is StopReason.COLLISION


# --- bad input fails before solving ---------------------------------------------------------
@pytest.fixture()
def no_solving(monkeypatch):
    def fail(*args, **kwargs):
        raise AssertionError("a loop was solved")

    monkeypatch.setattr(run_module, "solve_all", fail)
    monkeypatch.setattr(run_module, "solve_each", fail)


def test_an_off_manifold_given_entry_fails_before_solving(plain, no_solving):
    entries = plain.entries[:3].copy()
    entries[1] += 0.3
    job = replace(PEND5_JOB, entries=GivenEntries(entries))
    with pytest.raises(OffLoopConfigurationError):
        run_job(job)


def test_q_start_of_the_wrong_size_is_named(no_solving):
    job = replace(PEND5_JOB, q_start=(0.0, 0.1, 0.2))
    with pytest.raises(DimensionError, match="q_start"):
        run_job(job)


def test_given_entries_of_the_wrong_size_are_named(no_solving):
    job = replace(PEND5_JOB, entries=GivenEntries(np.zeros((2, 4))))
    with pytest.raises(DimensionError, match="entries row 0"):
        run_job(job)


def test_an_unreachable_loop_fails_before_solving(no_solving):
    far = LoopSpec(LoopKind.LINE, start=(7.0, 0.0), delta=(0.0, 1.0))  # pend5 reaches 5 m
    with pytest.raises(UnreachableTargetError, match="beyond the arm's reach"):
        run_job(replace(PEND5_JOB, loop=far, allow_unreachable=True))


def test_given_entries_are_solved_from_where_they_are(plain):
    job = replace(PEND5_JOB, entries=GivenEntries(plain.entries[[4, 2]]), timing=None)
    result = run_job(job)
    assert result.candidates == (plain.candidates[4], plain.candidates[2])


# --- Ctrl-C ----------------------------------------------------------------------------------
def test_ctrl_c_returns_what_is_finished(monkeypatch, untimed):
    def interrupted(arm, loop, configurations, band, progress, threads):
        raise SweepInterrupted(list(untimed.candidates[:5]))

    monkeypatch.setattr(run_module, "solve_all", interrupted)
    result = run_job(untimed.job)
    assert result.interrupted
    assert result.entry_index.tolist() == list(range(5))
    assert result.candidates == untimed.candidates[:5]
    assert len(result.cycle_times) == 5 and len(result.loop_seconds) == 5


def test_ctrl_c_one_at_a_time_keeps_the_wall_times(monkeypatch, untimed):
    real = run_module.solve_each

    def each(problem, configurations, clock):
        for n, item in enumerate(real(problem, configurations, clock)):
            if n == 4:
                raise KeyboardInterrupt
            yield item

    monkeypatch.setattr(run_module, "solve_each", each)
    result = run_job(replace(untimed.job, threads=1))
    assert result.interrupted and result.entry_index.tolist() == [0, 1, 2, 3]
    assert result.candidates == untimed.candidates[:4]
    assert np.all(np.isfinite(result.loop_seconds)) and len(result.loop_seconds) == 4


def test_one_thread_records_each_loops_wall_time(untimed):
    result = run_job(replace(untimed.job, threads=1))
    assert result.candidates == untimed.candidates
    assert np.all(result.loop_seconds > 0) and len(result.loop_seconds) == 12
    assert result.seconds.solve == pytest.approx(float(result.loop_seconds.sum()))
    assert np.all(np.isnan(untimed.loop_seconds))  # not measured in parallel


def test_score_all_scores_every_entry_without_choosing(untimed):
    result = run_job(replace(untimed.job, score_all="0m"))
    assert result.scores is not None and result.scores.at_qm is not None
    assert result.scores.at_band is None and result.ranking is None
    assert result.candidates == untimed.candidates
    np.testing.assert_array_equal(result.scores.q0, untimed.entries)


def test_ctrl_c_while_timing_keeps_every_loop_and_the_cycles_found(monkeypatch, plain):
    """Timing runs in chunks, one native call each; a Ctrl-C between chunks keeps the loops
    (finished) and the cycles of the chunks timed so far."""
    real = run_module.time_candidates
    calls = []

    def interrupted_after_one_chunk(*args, **kwargs):
        if len(calls) == 1:
            raise KeyboardInterrupt
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(run_module, "TIMING_CHUNK", 3)  # 12 candidates: four native calls
    monkeypatch.setattr(run_module, "time_candidates", interrupted_after_one_chunk)
    result = run_job(PEND5_JOB)
    assert result.interrupted
    assert result.candidates == plain.candidates and result.entry_index.tolist() == list(range(12))
    np.testing.assert_allclose(result.cycle_times[:3], plain.cycle_times[:3], rtol=1e-12)
    assert np.all(np.isnan(result.cycle_times[3:]))
    assert all("interrupted" in m for m in result.timing_messages[3:])
    assert result.fastest in (0, 1, 2) and result.order.tolist() == plain.order.tolist()


def test_timing_in_chunks_gives_the_cycles_of_one_call(monkeypatch, plain):
    monkeypatch.setattr(run_module, "TIMING_CHUNK", 5)  # 12 candidates: 5 + 5 + 2
    result = run_job(PEND5_JOB)
    np.testing.assert_allclose(result.cycle_times, plain.cycle_times, rtol=1e-12)
    assert result.bindings == plain.bindings and not result.interrupted


def test_ctrl_c_while_checking_keeps_the_loops_checked(monkeypatch, collision):
    real = run_module.check_loops
    calls = []

    def interrupted_after_five(*args, **kwargs):
        if len(calls) == 5:
            raise KeyboardInterrupt
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(run_module, "check_loops", interrupted_after_five)
    result = run_job(replace(PANDA_JOB, timing=None))
    assert result.interrupted
    rejected = np.flatnonzero(collision.precheck.colliding).tolist()
    solved = [i for i in range(20) if i not in rejected][:5]  # the five checked
    assert result.entry_index.tolist() == sorted(solved + rejected)
    for i, entry in enumerate(result.entry_index):
        assert result.candidates[i] == collision.candidates[entry]
        assert result.checks[i] == collision.checks[entry]
