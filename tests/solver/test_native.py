"""The native backend against the Python reference of rik_pin.

Same status, node count, node parameters s_k (1e-12), node configurations (1e-8 rad),
lengths (1e-9 relative), messages, Newton iterations and band steps; FK to 1e-12;
newton_batch against newton_solve; scores against scores_at to 1e-10 relative.

The extension is built by ``pip install`` (native/); these tests need it.
"""

from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import _native, loops, solver
from rik_pin.kinematics import load_robot
from rik_pin.scores import scores_at
from rik_pin.solver import BandOptions, NewtonOptions, StopReason, newton_solve
from rik_pin.solver import native as backend
from rik_pin.solver.sweep import solve_each

S_TOL, Q_TOL, LENGTH_RTOL, FK_TOL, SCORE_RTOL = 1e-12, 1e-8, 1e-9, 1e-12, 1e-10


@functools.cache
def arm_of(name: str):
    return load_robot(name, task_map="pose") if name == "panda" else load_robot(name)


#: The loops the study and the CLI run on each arm.
LOOPS = {
    "pend5": lambda arm: loops.line([3.5, 0.1], [0, 1]),
    "pend3": lambda arm: loops.line([2, 0.1], [0, 0.5]),
    "arm22": lambda arm: loops.line([1, 0, 0.5], [0.5, 0.5, 0.5]),
    "ur5": lambda arm: loops.tool_loop(arm, "rectangle", width=0.1, height=0.1),
    "panda": lambda arm: loops.tool_loop(arm, "line", delta=(0.1, 0, 0)),
    "kinova": lambda arm: loops.tool_loop(arm, "circle", radius=0.05),
}

#: Loops without a mirror symmetry through x(0) (see test_order_dependent_stops).
ASYMMETRIC = {
    "ur5": LOOPS["ur5"],
    "kinova": LOOPS["kinova"],
    "pend5-circle": lambda arm: loops.circle([3.0, 0.5], 0.4),
    "panda-circle": lambda arm: loops.tool_loop(arm, "circle", radius=0.05),
}

OPTIONS = {"limits": BandOptions(), "no-limits": BandOptions().without_limits()}


@functools.cache
def problem(name: str, loop_name: str | None = None):
    arm = arm_of(name.split("-")[0])
    loop = (ASYMMETRIC if loop_name else LOOPS)[loop_name or name](arm)
    entries = solver.sample_entry_configurations(
        arm, loop.start, 10, np.random.default_rng(0)
    ).configurations
    return arm, loop, entries


def reference(arm, loop, entries, options):
    """solve_each, which records a rejected entry instead of raising (as the CLI does)."""
    problem = solver.Problem(arm, loop, options)
    return [result for result, _ in solve_each(problem, entries, "python")]


def native_all(arm, loop, entries, options):
    return solver.solve_all(arm, loop, entries, options, backend="native")


def assert_same_loops(ref, nat):
    assert len(ref) == len(nat)
    for i, (r, n) in enumerate(zip(ref, nat, strict=True)):
        where = f"entry {i}"
        assert n.status == r.status, where
        assert n.message == r.message, where
        assert n.node_count == r.node_count, where
        np.testing.assert_allclose(n.s, r.s, rtol=0, atol=S_TOL, err_msg=where)
        np.testing.assert_allclose(n.q, r.q, rtol=0, atol=Q_TOL, err_msg=where)
        np.testing.assert_allclose(n.x, r.x, rtol=0, atol=1e-12, err_msg=where)
        np.testing.assert_allclose(n.q_m, r.q_m, rtol=0, atol=Q_TOL, err_msg=where)
        assert n.newton_iterations == r.newton_iterations, where
        assert n.band_steps == r.band_steps, where
        for field in ("length_rad", "max_error", "integral_error"):
            a, b = getattr(r, field), getattr(n, field)
            assert (np.isnan(a) and np.isnan(b)) or abs(a - b) <= LENGTH_RTOL * abs(a) + 1e-14, (
                where,
                field,
            )


# --- the band --------------------------------------------------------------------------
@pytest.mark.parametrize("options_name", OPTIONS)
@pytest.mark.parametrize("name", LOOPS)
def test_solve_agrees_with_python(name, options_name):
    arm, loop, entries = problem(name)
    options = OPTIONS[options_name]
    assert_same_loops(
        reference(arm, loop, entries, options), native_all(arm, loop, entries, options)
    )


@pytest.mark.parametrize("name", ["pend5", "arm22", "panda", "kinova"])
def test_entry_polish_and_rejection(name):
    """Slightly-off entries are polished, far ones and non-finite ones rejected, alike."""
    arm, loop, entries = problem(name)
    rng = np.random.default_rng(3)
    steps = rng.normal(size=(6, arm.nv)) * np.array([1e-7, 1e-6, 3e-5, 3e-4, 1e-2, 5e-2])[:, None]
    off = np.array([arm.integrate(q, v) for q, v in zip(entries[:6], steps, strict=True)])
    bad = entries[:1].copy()
    bad[0, 0] = np.nan
    trial = np.vstack([off, bad])
    options = BandOptions()
    ref = reference(arm, loop, trial, options)
    assert {r.status for r in ref} >= {solver.StopReason.REJECTED}
    assert_same_loops(ref, native_all(arm, loop, trial, options))


STOPS = {
    "node_cap": BandOptions(max_nodes=6, tolerance=1e-5),
    "stalled": BandOptions(min_segment=0.02, tolerance=1e-6),
    "newton_failed": BandOptions(newton=NewtonOptions(max_iterations=3)),
    "integral": BandOptions(criterion="integral", tolerance=1e-7),
    "faithful": BandOptions.faithful(),
    "coarse": BandOptions(tolerance=1e-5, points_per_segment=8, resolution=64),
}


@pytest.mark.parametrize("stop", STOPS)
@pytest.mark.parametrize("loop_name", [*LOOPS, *ASYMMETRIC])
def test_order_dependent_stops(loop_name, stop):
    """Stops that depend on the order of the band steps, on every loop.

    On an out-and-back line the two halves of the band are mirror images whose errors differ
    only by rounding; both backends take the first segment within a relative 1e-9 of the
    largest error, so the node cap, a stall, a failure and the integral criterion agree too.
    """
    arm, loop, entries = problem(loop_name, loop_name if loop_name in ASYMMETRIC else None)
    options = STOPS[stop]
    assert_same_loops(
        reference(arm, loop, entries, options), native_all(arm, loop, entries, options)
    )


def test_threads_give_identical_results():
    arm, loop, entries = problem("kinova")
    args = (
        backend.native_arm(arm),
        backend.native_loop(loop),
        entries,
        backend.native_options(BandOptions()),
    )
    one, two = _native.solve_band(*args, 1), _native.solve_band(*args, 2)
    for a, b in zip(one, two, strict=True):
        assert a[:2] == b[:2] and a[4:9] == b[4:9]
        for x, y in zip(a[2:4] + a[9:], b[2:4] + b[9:], strict=True):
            np.testing.assert_array_equal(x, y)


# --- kinematics and loops --------------------------------------------------------------
@pytest.mark.parametrize("name", LOOPS)
def test_fk_and_loop_points(name):
    arm, loop, _ = problem(name)
    rng = np.random.default_rng(1)
    Q = np.array([arm.random_configuration(rng) for _ in range(200)])
    np.testing.assert_allclose(
        backend.fk_native(arm, Q, threads=2), np.array([arm.fk(q) for q in Q]), rtol=0, atol=FK_TOL
    )
    s = np.concatenate([np.linspace(0.0, loop.s_max, 1001), [loop.s_max, 2 * loop.s_max, -0.1]])
    s = s if not isinstance(loop, loops.CircleLoop) else s[s >= 0]  # circles do not clip s < 0
    native = backend.native_loop(loop)
    assert native.s_max == loop.s_max and native.dim == loop.dim
    np.testing.assert_allclose(native.point(s), loop.point(s), rtol=0, atol=1e-12)
    assert np.array_equal(native.point(np.array([loop.s_max])), loop.point(np.array([loop.s_max])))


# --- Newton ----------------------------------------------------------------------------
@pytest.mark.parametrize("limits", [True, False])
@pytest.mark.parametrize("name", LOOPS)
def test_newton_batch_agrees_with_newton_solve(name, limits):
    arm, loop, entries = problem(name)
    rng = np.random.default_rng(2)
    starts = np.array([arm.random_configuration(rng) for _ in range(len(entries))])
    targets = loop.point(rng.uniform(0, loop.s_max, len(entries)))
    options = replace(NewtonOptions(), joint_limits=limits)
    for anchors in ((), (entries,), (entries, entries[::-1])):
        Q, converged, errors, iterations = _native.newton_batch(
            backend.native_arm(arm),
            starts,
            targets,
            [np.asarray(a) for a in anchors],
            backend.native_newton_options(options),
            2,
        )
        for i in range(len(starts)):
            ref = newton_solve(arm, starts[i], targets[i], options, [a[i] for a in anchors])
            assert converged[i] == ref.converged and iterations[i] == ref.iterations, i
            np.testing.assert_allclose(Q[i], ref.q, rtol=0, atol=Q_TOL)
            if ref.converged:
                assert errors[i] < options.tolerance
            else:
                assert errors[i] == pytest.approx(ref.error, rel=1e-6, abs=1e-12)


# --- scores ----------------------------------------------------------------------------
@pytest.mark.parametrize("name", [*LOOPS, "pend5-circle"])
def test_scores_agree_with_scores_at(name):
    arm, loop, entries = problem(name) if name in LOOPS else problem(name, name)
    rng = np.random.default_rng(4)
    Q = np.vstack([entries, [arm.random_configuration(rng) for _ in range(500)]])
    Q[3] = np.nan  # non-finite rows are NaN rows
    if arm.is_vector_space and arm.kind.value == "xy":
        Q[4] = 0.0  # a stretched pendulum: d_min = 0, inf scores, never NaN
    ref, nat = scores_at(arm, loop, Q, "python"), scores_at(arm, loop, Q, "native")
    assert np.array_equal(np.isnan(ref), np.isnan(nat))
    assert np.array_equal(np.isinf(ref), np.isinf(nat))
    finite = np.isfinite(ref)
    np.testing.assert_allclose(nat[finite], ref[finite], rtol=SCORE_RTOL, atol=0)


# --- the boundary ----------------------------------------------------------------------
def test_built_against_the_running_pinocchio():
    assert _native.PINOCCHIO_VERSION == pin.__version__
    # every band stop reason; "collision" is set by the collision layer after the band
    assert set(_native.STATUS_NAMES) == {s.value for s in StopReason} - {"collision"}


def test_options_cross_the_boundary():
    options = BandOptions(criterion="integral", tolerance=2e-4, max_nodes=77).without_limits()
    native = backend.native_options(replace(options, newton=replace(options.newton, max_step=None)))
    assert native.criterion == 1 and native.tolerance == 2e-4 and native.max_nodes == 77
    assert native.newton.joint_limits is False and native.newton.max_step is None
    native.newton.eta = 0.3  # nested options are edited in place
    assert native.newton.eta == 0.3
    with pytest.raises(ValueError):
        native.newton.max_iterations = 0
        native.validate()


def test_bad_inputs_raise():
    arm, loop, entries = problem("pend3")
    with pytest.raises(ValueError):
        _native.solve_band(
            backend.native_arm(arm), backend.native_loop(loop), entries[:, :2],
            backend.native_options(BandOptions()),
        )  # fmt: skip
    with pytest.raises(ValueError):
        _native.Arm(arm.model.saveToString(), 10_000, 0, 0.1)


def test_use_threads_caps_the_native_threads():
    import os

    assert backend.default_threads(1000) == (os.cpu_count() or 1)
    with backend.use_threads(1):
        assert backend.default_threads(1000) == 1
        with backend.use_threads(None):
            assert backend.default_threads(1000) == (os.cpu_count() or 1)
        assert backend.default_threads(1000) == 1
    assert backend.default_threads(0) == 1  # never zero threads


def test_backend_names_are_validated():
    from rik_pin.errors import UnknownChoiceError

    arm, loop, entries = problem("pend3")
    with pytest.raises(UnknownChoiceError, match="unknown backend 'gpu'.*native, python"):
        solver.solve(arm, loop, entries[0], backend="gpu")
