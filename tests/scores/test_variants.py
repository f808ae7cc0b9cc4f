"""Where scores are evaluated: at q0, the 0+m mean with q_m, and the coarse band's mean."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

import rik_pin.scores.variants as variants_module
from rik_pin.errors import RikError, UnknownChoiceError, UnknownScoreError
from rik_pin.loops import line
from rik_pin.scores import (
    EntryScores,
    Score,
    ScoreTimings,
    Variant,
    coarse_band_steps,
    combine,
    entry_scores,
    first_band_steps,
    scores_at,
)
from rik_pin.solver import (
    BandOptions,
    newton_solve,
    sample_entry_configurations,
    solve_all,
)


def pin_positions(arm, Q):
    data = arm.model.createData()
    out = []
    for q in Q:
        pin.framesForwardKinematics(arm.model, data, q)
        out.append(data.oMf[arm.frame_id].translation[: arm.m].copy())
    return np.array(out)


@pytest.fixture(scope="module")
def task(pend3):
    loop = line([2.0, 0.1], [0.0, 0.6])
    Q = sample_entry_configurations(pend3, loop.start, 6, np.random.default_rng(5)).configurations
    return pend3, loop, Q


def test_variant_enum():
    assert [v.value for v in Variant] == ["q0", "0m", "band"]
    assert Variant.parse("0m") is Variant.ZERO_M and Variant.ZERO_M.label == "0+m"
    assert "coarse band" in Variant.BAND.description
    with pytest.raises(UnknownChoiceError, match="0m, band, q0"):
        Variant.parse("mean")


def test_combine_is_the_plain_mean_of_the_nodes():
    at_q0 = np.array([[1.0, 2.0, 3.0, 4.0, 5.0]])
    at_qm = np.array([[3.0, 2.0, 1.0, 0.0, 7.0]])
    at_band = np.array([[[5.0, 6.0, 7.0, 8.0, 9.0]], [[-1.0, 2.0, 1.0, 0.0, 3.0]]])
    np.testing.assert_array_equal(combine("q0", at_q0, None, None), at_q0)
    np.testing.assert_array_equal(combine("0m", at_q0, at_qm, None), [[2.0, 2.0, 2.0, 2.0, 6.0]])
    # (q0 + q1 + q_m + q2) / 4, column by column
    np.testing.assert_array_equal(
        combine(Variant.BAND, at_q0, at_qm, at_band), [[2.0, 3.0, 3.0, 3.0, 6.0]]
    )
    with pytest.raises(RikError, match="'0m' need band steps"):
        combine("0m", at_q0, None, None)
    with pytest.raises(RikError, match="'band' need band steps"):
        combine("band", at_q0, at_qm, None)


def test_q0_variant_runs_no_band_step(task, monkeypatch):
    arm, loop, Q = task

    def forbidden(*args, **kwargs):
        raise AssertionError("a band step ran for the q0 variant")

    monkeypatch.setattr(variants_module, "newton_batch", forbidden)
    scores = entry_scores(arm, loop, Q, "q0")
    assert scores.q_m is None and scores.at_qm is None and scores.at_band is None
    np.testing.assert_array_equal(scores.table("q0"), scores.at_q0)
    assert scores.at_q0.shape == (len(Q), len(Score))
    for variant in ("0m", "band"):
        with pytest.raises(RikError, match="band steps that were not run"):
            scores.table(variant)
    with pytest.raises(RikError):
        scores.column("lhat", "band")
    assert scores.timings.first_steps == 0.0 and scores.timings.band_steps == 0.0


def test_first_band_steps_are_the_solved_loops_q_m(task):
    arm, loop, Q = task
    options = BandOptions()
    q_m = first_band_steps(arm, loop, Q, options)
    loops = solve_all(arm, loop, Q, options)
    for k, result in enumerate(loops):
        np.testing.assert_allclose(q_m[k], result.q_m, atol=1e-12)
    np.testing.assert_allclose(pin_positions(arm, q_m), np.tile([2.0, 0.7], (len(Q), 1)), atol=1e-9)


def test_0m_is_the_mean_with_q_m(task):
    arm, loop, Q = task
    options = BandOptions()
    scores = entry_scores(arm, loop, Q, "0m", options)
    assert scores.at_band is None
    for k, q in enumerate(Q):
        q_m = newton_solve(arm, q, [2.0, 0.7], options.newton, anchors=(q, q)).q
        np.testing.assert_allclose(scores.q_m[k], q_m, atol=1e-12)
        expected = 0.5 * (scores_at(arm, loop, q[None])[0] + scores_at(arm, loop, q_m[None])[0])
        np.testing.assert_allclose(scores.table("0m")[k], expected, rtol=1e-12)
    np.testing.assert_array_equal(scores.column("e4", "0m"), scores.table("0m")[:, 3])
    with pytest.raises(UnknownScoreError, match="e1, e2, e3, e4, lhat"):
        scores.column("e9")


def test_given_q_m_is_used_not_recomputed(task, monkeypatch):
    arm, loop, Q = task
    q_m = first_band_steps(arm, loop, Q)

    def forbidden(*args, **kwargs):
        raise AssertionError("q_m was recomputed")

    monkeypatch.setattr(variants_module, "first_band_steps", forbidden)
    scores = entry_scores(arm, loop, Q, "0m", q_m=q_m)
    np.testing.assert_array_equal(scores.q_m, q_m)
    np.testing.assert_allclose(scores.at_qm, scores_at(arm, loop, q_m))


def test_band_variant_is_the_mean_over_the_coarse_band(task):
    arm, loop, Q = task
    coarse = coarse_band_steps(arm, loop, Q)
    assert coarse.s == pytest.approx((0.3, 0.6, 0.9))
    for nodes, y in ((coarse.q_first, 0.4), (coarse.q_m, 0.7), (coarse.q_second, 0.4)):
        np.testing.assert_allclose(
            pin_positions(arm, nodes), np.tile([2.0, y], (len(Q), 1)), atol=1e-9
        )
    scores = entry_scores(arm, loop, Q, "band")
    expected = 0.25 * sum(
        scores_at(arm, loop, n) for n in (Q, coarse.q_first, coarse.q_m, coarse.q_second)
    )
    np.testing.assert_allclose(scores.table("band"), expected, rtol=1e-12)
    np.testing.assert_allclose(
        scores.column("lhat", "band"), expected[:, Score.LHAT.column], rtol=1e-12
    )
    assert scores.timings.band_steps > 0.0 and scores.timings.first_steps > 0.0


def test_a_failed_band_step_gives_nan_scores(task):
    arm, loop, Q = task
    options = BandOptions()
    hopeless = replace(options, newton=replace(options.newton, max_iterations=1))
    scores = entry_scores(arm, loop, Q, "band", hopeless)
    assert np.all(np.isnan(scores.q_m))
    assert np.all(np.isnan(scores.table("0m"))) and np.all(np.isnan(scores.table("band")))
    assert np.all(np.isfinite(scores.table("q0")))


def test_scores_at_non_finite_rows_are_nan(task):
    arm, loop, Q = task
    mixed = Q[:3].copy()
    mixed[1, 0] = np.nan
    out = scores_at(arm, loop, mixed)
    assert np.all(np.isnan(out[1])) and np.all(np.isfinite(out[[0, 2]]))
    np.testing.assert_allclose(out[[0, 2]], scores_at(arm, loop, Q[[0, 2]]))


def test_timings_total_by_variant():
    timings = ScoreTimings(scores=1.0, first_steps=10.0, band_steps=100.0)
    assert timings.total("q0") == 1.0
    assert timings.total("0m") == 1.0 + 10.0
    assert timings.total("band") == 1.0 + 10.0 + 100.0


def test_entry_scores_compare_and_hash_by_value():
    q0 = np.array([[0.1, 0.2, 0.3]])
    at_q0 = np.arange(5.0)[None]
    a = EntryScores(q0, at_q0, timings=ScoreTimings(0.5))
    b = EntryScores(q0.copy(), at_q0.copy(), timings=ScoreTimings(0.5))
    assert a == b and hash(a) == hash(b)
    assert a != EntryScores(q0, at_q0 + 1e-12, timings=ScoreTimings(0.5))
    assert a != EntryScores(q0, at_q0, q_m=q0, at_qm=at_q0, timings=ScoreTimings(0.5))
    nan = np.full((1, 5), np.nan)
    assert EntryScores(q0, nan) == EntryScores(q0, nan.copy())


def test_scores_at_a_singular_configuration_are_inf_not_nan(pend3):
    loop = line([2.0, 0.1], [0.0, 0.2])
    e2 = [
        scores_at(pend3, loop, np.array([[0.3, eps, eps]]))[0, Score.E2.column]
        for eps in (1e-1, 1e-2, 1e-3, 1e-4, 1e-6)
    ]
    assert np.all(np.diff(e2) > 0) and e2[-1] > 1e5
    stretched = scores_at(pend3, loop, np.array([[0.3, 0.0, 0.0]]))[0]  # every link aligned
    assert not np.any(np.isnan(stretched))
    assert np.isinf(stretched[Score.E2.column]) and np.isinf(stretched[Score.E3.column])
