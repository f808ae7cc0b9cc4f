"""Every score of N entries in one native call agrees with the step-by-step path.

:func:`rik_pin.scores.entry_scores` runs the Jacobians, the SVD scores, the batched Newton
for q_m, the coarse band's two further Newton runs and their scores in one call into the
extension. :func:`rik_pin.reference.entry_scores` is the path it replaced: the batched
Newton runs of ``first_band_steps`` and ``coarse_band_steps`` (the start of each half-way
run interpolated in Python), then the scores at each set of nodes.
"""

from dataclasses import replace

import numpy as np
import pytest

import rik_pin.scores.variants as variants_module
from rik_pin import load_robot, loops, reference
from rik_pin.errors import DimensionError
from rik_pin.scores import ScoreTimings, Variant, entry_scores, scores_at
from rik_pin.solver import BandOptions, sample_entry_configurations, use_threads

#: Relative tolerance on scores and absolute one on configurations [rad]: both sides run
#: the same native kernels, so they agree to rounding on any CPU (here: bit for bit).
SCORE_RTOL, Q_TOL = 1e-9, 1e-8
#: Against the Python scores (Pinocchio's Python bindings, numpy's LAPACK SVD).
PYTHON_SCORE_RTOL = 1e-8

ARMS = {
    "pend5": (lambda: load_robot("pend5"), lambda arm: loops.line([3.5, 0.1], [0, 1])),
    "arm22": (lambda: load_robot("arm22"), lambda arm: loops.line([1, 0, 0.5], [0.5] * 3)),
    "ur5": (
        lambda: load_robot("ur5", task_map="xyz"),
        lambda arm: loops.tool_loop(arm, "rectangle", width=0.1, height=0.1),
    ),
    "panda": (
        lambda: load_robot("panda", task_map="pose"),
        lambda arm: loops.tool_loop(arm, "line", delta=(0.1, 0, 0)),
    ),
    "kinova": (  # continuous joints: nq = 9 != nv = 6
        lambda: load_robot("kinova", task_map="xyz"),
        lambda arm: loops.tool_loop(arm, "circle", radius=0.05),
    ),
}

_CACHE: dict[str, tuple] = {}


def case(name: str):
    """The arm, its loop and 24 entries: 20 sampled, one not finite, three random."""
    if name not in _CACHE:
        make_arm, make_loop = ARMS[name]
        arm = make_arm()
        loop = make_loop(arm)
        rng = np.random.default_rng(11)
        entries = sample_entry_configurations(arm, loop.start, 20, rng).configurations
        others = np.array([arm.random_configuration(rng) for _ in range(3)])  # off x(0)
        bad = np.full((1, arm.nq), np.nan)
        _CACHE[name] = (arm, loop, np.vstack([entries[:5], bad, entries[5:], others]))
    return _CACHE[name]


def assert_same(new, old, rtol=SCORE_RTOL):
    """Same NaN/inf pattern (statuses) and values within the tolerances."""
    for name in ("at_q0", "q_m", "at_qm", "at_band"):
        a, b = getattr(new, name), getattr(old, name)
        if b is None:
            assert a is None, name
            continue
        assert a.shape == b.shape, name
        assert np.array_equal(np.isnan(a), np.isnan(b)), name
        assert np.array_equal(np.isinf(a), np.isinf(b)), name
        finite = np.isfinite(b)
        if name == "q_m":
            np.testing.assert_allclose(a[finite], b[finite], rtol=0, atol=Q_TOL, err_msg=name)
        else:
            np.testing.assert_allclose(a[finite], b[finite], rtol=rtol, atol=0, err_msg=name)


@pytest.mark.parametrize("name", list(ARMS))
@pytest.mark.parametrize("variant", list(Variant))
def test_single_call_agrees_with_the_step_by_step_path(name, variant):
    arm, loop, Q = case(name)
    options = BandOptions()
    new = entry_scores(arm, loop, Q, variant, options)
    old = reference.entry_scores(arm, loop, Q, variant, options, scores=scores_at)
    assert_same(new, old)
    np.testing.assert_array_equal(new.q0, Q)
    assert np.all(np.isnan(new.at_q0[5]))  # the non-finite entry
    if variant is not Variant.Q0:
        assert np.all(np.isnan(new.q_m[5])) and np.all(np.isnan(new.at_qm[5]))
        assert np.count_nonzero(np.all(np.isfinite(new.q_m), axis=1)) >= 15  # most converge
    if variant is Variant.BAND:
        assert np.all(np.isnan(new.at_band[:, 5]))
        for v in Variant:  # every variant below it is there too
            assert new.table(v).shape == (len(Q), 5)


@pytest.mark.parametrize("name", ["pend5", "panda", "kinova"])
def test_single_call_agrees_with_the_python_scores(name):
    arm, loop, Q = case(name)
    new = entry_scores(arm, loop, Q, Variant.BAND)
    assert_same(new, reference.entry_scores(arm, loop, Q, Variant.BAND), PYTHON_SCORE_RTOL)


def test_band_nodes_reach_the_loop_at_their_s():
    arm, loop, Q = case("arm22")
    s_m = loop.farthest_s
    s = np.array([s_m, 0.5 * s_m, 0.5 * (s_m + loop.s_max)])
    out = variants_module.entry_scores_native(arm, loop, Q, 2, loop.point(s), BandOptions().newton)
    coarse = variants_module.coarse_band_steps(arm, loop, Q, BandOptions(), out.q_m)
    for nodes, old, s_node in zip(
        (out.q_m, out.q_first, out.q_second),
        (coarse.q_m, coarse.q_first, coarse.q_second),
        s,
        strict=True,
    ):
        ok = np.all(np.isfinite(nodes), axis=1)
        assert np.array_equal(ok, np.all(np.isfinite(old), axis=1)) and ok.sum() >= 15
        np.testing.assert_allclose(nodes[ok], old[ok], rtol=0, atol=Q_TOL)
        reached = arm.fk_batch(nodes[ok])
        np.testing.assert_allclose(
            reached, np.tile(loop.point([s_node])[0], (len(reached), 1)), atol=1e-9
        )
    assert out.phase_seconds.shape == (3,) and np.all(out.phase_seconds > 0)


def test_given_q_m_replaces_the_first_newton_run():
    arm, loop, Q = case("ur5")
    q_m = variants_module.first_band_steps(arm, loop, Q)
    q_m[2] = Q[2]  # any configuration given is used as it is
    for variant in (Variant.ZERO_M, Variant.BAND):
        new = entry_scores(arm, loop, Q, variant, q_m=q_m)
        np.testing.assert_array_equal(new.q_m, q_m)
        assert_same(new, reference.entry_scores(arm, loop, Q, variant, q_m=q_m, scores=scores_at))
    at_q0 = entry_scores(arm, loop, Q, Variant.Q0, q_m=q_m)  # q0 needs no q_m
    assert at_q0.q_m is None and at_q0.at_qm is None


def test_failing_newton_gives_nan_nodes_and_scores_not_an_error():
    arm, loop, Q = case("pend5")
    options = BandOptions()
    hopeless = replace(options, newton=replace(options.newton, max_iterations=1))
    new = entry_scores(arm, loop, Q, Variant.BAND, hopeless)
    assert_same(new, reference.entry_scores(arm, loop, Q, Variant.BAND, hopeless, scores=scores_at))
    assert np.all(np.isnan(new.q_m)) and np.all(np.isnan(new.at_band))
    assert np.all(np.isfinite(np.delete(new.at_q0, 5, axis=0)))


def test_the_threads_do_not_change_the_results():
    arm, loop, Q = case("kinova")
    with use_threads(1):
        one = entry_scores(arm, loop, Q, Variant.BAND)
    with use_threads(2):
        two = entry_scores(arm, loop, Q, Variant.BAND)
    for name in ("at_q0", "q_m", "at_qm", "at_band"):
        np.testing.assert_array_equal(getattr(one, name), getattr(two, name))


def test_one_native_call_and_no_per_variant_steps(monkeypatch):
    """The scoring makes exactly one call into the extension: no Python loop over entries,
    variants or scores, none of the per-variant batched helpers."""
    arm, loop, Q = case("pend5")
    calls = []
    native = variants_module.entry_scores_native

    def counted(*args, **kwargs):
        calls.append(args[3])
        return native(*args, **kwargs)

    def forbidden(*args, **kwargs):
        raise AssertionError("a per-variant step was called")

    monkeypatch.setattr(variants_module, "entry_scores_native", counted)
    for name in ("newton_batch", "scores_native", "first_band_steps", "coarse_band_steps"):
        monkeypatch.setattr(variants_module, name, forbidden)
    monkeypatch.setattr(variants_module, "scores_at", forbidden)
    for level, variant in enumerate(Variant):
        entry_scores(arm, loop, Q, variant)
        assert calls == list(range(level + 1))


def test_phase_timings_share_out_the_call():
    arm, loop, Q = case("arm22")
    with use_threads(1):
        band = entry_scores(arm, loop, np.tile(Q, (20, 1)), Variant.BAND).timings
        q0 = entry_scores(arm, loop, Q, Variant.Q0).timings
    assert band.scores > 0 and band.first_steps > band.scores and band.band_steps > band.scores
    assert band.total("q0") < band.total("0m") < band.total("band")
    assert q0.scores > 0 and q0.first_steps == 0.0 and q0.band_steps == 0.0


def test_timings_best_of_repeats():
    a, b = ScoreTimings(1.0, 5.0, 2.0), ScoreTimings(2.0, 4.0, 3.0)
    assert a.best(b) == ScoreTimings(1.0, 4.0, 2.0) == b.best(a)


def test_shapes_are_checked_and_no_entries_give_empty_tables():
    arm, loop, Q = case("pend5")
    with pytest.raises(DimensionError, match="nq = 5"):
        entry_scores(arm, loop, Q[:, :4], Variant.BAND)
    with pytest.raises(DimensionError, match="q_m must have the entries' shape"):
        entry_scores(arm, loop, Q, Variant.ZERO_M, q_m=Q[:3])
    empty = entry_scores(arm, loop, np.zeros((0, arm.nq)), Variant.BAND)
    assert empty.table(Variant.BAND).shape == (0, 5) and empty.q_m.shape == (0, arm.nq)
