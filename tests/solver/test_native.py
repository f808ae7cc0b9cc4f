"""The native core against its Python form, :mod:`rik_pin.reference`.

The two sum and round differently (Eigen's sums in C++; numpy's pairwise and SIMD sums in
Python, which depend on the CPU and the numpy build), so they agree within tolerances, not
bit for bit: the same status always; where the node sets agree (same count, s_k within
1e-12), node configurations within 1e-8 rad, lengths within 1e-9 relative, the tracking
errors, the messages (numbers to their printed digits) and the Newton iterations; FK and
loop points to 1e-12; newton_batch against newton_solve; the scores to 1e-10 relative.

Where the node sets differ, one of the band's float comparisons must have been a tie within
rounding, which may go either way: the reference measures how close each decision came
(:func:`rik_pin.reference.decision_margin`), and the test accepts differing node sets only
where that margin is below :data:`TIE_MARGIN`, so that a real disagreement still fails.

The extension is built by ``pip install`` (native/); these tests need it.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import importlib
import inspect
import re
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import _native, loops, reference, solver
from rik_pin.errors import NativeError, NativeInputError, RikError
from rik_pin.kinematics import load_robot
from rik_pin.scores import scores_at
from rik_pin.solver import BandOptions, NewtonOptions, StopReason, Tracking, newton_solve
from rik_pin.solver import native as backend

S_TOL, Q_TOL, LENGTH_RTOL, FK_TOL, SCORE_RTOL = 1e-12, 1e-8, 1e-9, 1e-12, 1e-10
#: Absolute slack of the max and integral tracking errors [m, m^2]: the node configurations
#: of the two sides differ by up to about 1e-10 rad on bands of thousands of nodes (each
#: Newton run stops somewhere inside its 1e-10 m tolerance), which moves errors of 1e-5 m
#: by up to about 1e-8 relative (measured: 9.5e-9, pend5 with the integral criterion).
ERROR_ATOL = 1e-12
#: A band decision whose compared values lie within this relative gap of each other (the
#: reference's decision_margin) may go either way between the two sides, since their
#: errors differ by up to about 1e-8 relative. Measured on this machine: the node sets agree
#: on every case of this file but test_an_exact_tie_is_detected's; the closest decisions
#: are the integral criterion's stop on pend5 (margin 2e-8), kinova and pend5-circle (3e-8
#: to 4e-8) and the faithful options on pend5-circle (5e-8): those may go the other way on
#: another CPU or numpy build.
TIE_MARGIN = 1e-7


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

#: The default tracking check is the certified bound (Tracking.BOUND; pose tasks use the
#: grid); the grid-* options keep the paper's dense grid (Tracking.GRID) covered.
OPTIONS = {
    "limits": BandOptions(),
    "no-limits": BandOptions().without_limits(),
    "no-continuation": BandOptions(continuation=0),
    "grid-limits": BandOptions(tracking=Tracking.GRID),
    "grid-no-limits": BandOptions(tracking=Tracking.GRID).without_limits(),
}


@functools.cache
def problem(name: str, loop_name: str | None = None):
    arm = arm_of(name.split("-")[0])
    loop = (ASYMMETRIC if loop_name else LOOPS)[loop_name or name](arm)
    entries = solver.sample_entry_configurations(
        arm, loop.start, 10, np.random.default_rng(0)
    ).configurations
    return arm, loop, entries


def reference_loops(arm, loop, entries, options):
    """The reference's loops (a rejected entry recorded, as the CLI does) and their margins."""
    margins: list[float] = []
    return reference.solve_all(arm, loop, entries, options, margins), margins


def native_all(arm, loop, entries, options):
    return solver.solve_all(arm, loop, entries, options)


NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def assert_same_message(a: str, b: str, where: str) -> None:
    """The same words, and the same numbers to the digits printed (``.3g``: within 1e-2)."""
    assert NUMBER.sub("#", a) == NUMBER.sub("#", b), (where, a, b)
    for x, y in zip(NUMBER.findall(a), NUMBER.findall(b), strict=True):
        assert float(x) == pytest.approx(float(y), rel=1e-2, abs=1e-12), (where, a, b)


def same_nodes(r, n) -> bool:
    """The same node count and node parameters s_k within :data:`S_TOL`."""
    return r.node_count == n.node_count and bool(np.all(np.abs(r.s - n.s) <= S_TOL))


def assert_same_loops(ref_and_margins, nat):
    ref, margins = ref_and_margins
    assert len(ref) == len(nat)
    for i, (r, n, margin) in enumerate(zip(ref, nat, margins, strict=True)):
        where = f"entry {i}"
        assert n.status == r.status, where
        if not same_nodes(r, n):
            # the one accepted difference: a decision of the band was a tie within rounding
            assert margin < TIE_MARGIN, (
                f"{where}: the node sets differ ({n.node_count} native, {r.node_count} "
                f"reference), but no decision came within {TIE_MARGIN:g} (closest {margin:.2g})"
            )
            continue
        assert_same_message(n.message, r.message, where)
        np.testing.assert_allclose(n.q, r.q, rtol=0, atol=Q_TOL, err_msg=where)
        np.testing.assert_allclose(n.x, r.x, rtol=0, atol=1e-11, err_msg=where)
        np.testing.assert_allclose(n.q_m, r.q_m, rtol=0, atol=Q_TOL, err_msg=where)
        assert n.band_steps == r.band_steps, where
        assert n.recovered_steps == r.recovered_steps, where
        # a Newton error within rounding of its tolerance stops one iteration later or sooner
        slack = max(1, r.newton_iterations // 100)
        assert abs(n.newton_iterations - r.newton_iterations) <= slack, where
        for field, atol in (("length_rad", 0.0), ("max_error", ERROR_ATOL),
                            ("integral_error", ERROR_ATOL)):  # fmt: skip
            a, b = getattr(r, field), getattr(n, field)
            assert (np.isnan(a) and np.isnan(b)) or abs(a - b) <= LENGTH_RTOL * abs(a) + atol, (
                where,
                field,
            )


# --- the band --------------------------------------------------------------------------
@pytest.mark.parametrize("options_name", OPTIONS)
@pytest.mark.parametrize("name", LOOPS)
def test_solve_agrees_with_the_reference(name, options_name):
    arm, loop, entries = problem(name)
    options = OPTIONS[options_name]
    assert_same_loops(
        reference_loops(arm, loop, entries, options), native_all(arm, loop, entries, options)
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
    ref = reference_loops(arm, loop, trial, options)
    assert {r.status for r in ref[0]} >= {solver.StopReason.REJECTED}
    assert_same_loops(ref, native_all(arm, loop, trial, options))


STOPS = {
    "node_cap": BandOptions(max_nodes=6, tolerance=1e-5),
    "stalled": BandOptions(min_segment=0.02, tolerance=1e-6),
    "newton_failed": BandOptions(newton=NewtonOptions(max_iterations=3)),
    # Newton cut short: band steps that continuation recovers (and walks that fail)
    "continued": BandOptions(newton=NewtonOptions(max_iterations=8)),
    "continued-off": BandOptions(newton=NewtonOptions(max_iterations=8), continuation=0),
    "integral": BandOptions(criterion="integral", tolerance=1e-7),
    "faithful": BandOptions.faithful(),
    "coarse": BandOptions(
        tolerance=1e-5, points_per_segment=8, resolution=64, tracking=Tracking.GRID
    ),
    "grid-node_cap": BandOptions(max_nodes=6, tolerance=1e-5, tracking=Tracking.GRID),
    # the bound's refinement cut short: segments given up at the sample cap and split
    "bound-capped": BandOptions(tolerance=1e-5, bound_points=2, bound_samples=6),
}


@pytest.mark.parametrize("stop", STOPS)
@pytest.mark.parametrize("loop_name", [*LOOPS, *ASYMMETRIC])
def test_order_dependent_stops(loop_name, stop):
    """Stops that depend on the order of the band steps, on every loop.

    On an out-and-back line the two halves of the band are mirror images whose errors differ
    only by rounding; both sides take the first segment within a relative 1e-9 of the
    largest error, so the node cap, a stall, a failure and the integral criterion agree too
    (up to the ties that assert_same_loops accepts).
    """
    arm, loop, entries = problem(loop_name, loop_name if loop_name in ASYMMETRIC else None)
    options = STOPS[stop]
    assert_same_loops(
        reference_loops(arm, loop, entries, options), native_all(arm, loop, entries, options)
    )


def test_an_exact_tie_is_detected():
    """An odd grid puts the first segment's peak between two mirror points of the line.

    The first band step on an out-and-back line holds q0 still, so the error is
    |x(s) - x(0)|, symmetric about s_max / 2; with 17 points per segment the two middle grid
    points are mirror images whose errors differ only by rounding, and the argmax may take
    either. The reference measures that margin as (about) 0, which is what lets
    assert_same_loops accept node sets that differ there; a symmetric grid (the default,
    even) has its peak on a grid point and no such tie.
    """
    arm, loop, entries = problem("pend5")
    options = BandOptions(points_per_segment=17, resolution=17, tracking=Tracking.GRID)
    ref = reference_loops(arm, loop, entries[:3], options)
    assert max(ref[1]) < 1e-12
    nat = native_all(arm, loop, entries[:3], options)
    assert_same_loops(ref, nat)
    middle = {round(8 / 17 * loop.s_max, 9), round(9 / 17 * loop.s_max, 9)}
    for result in (*ref[0], *nat):  # s* of the first step: one of the two, on both sides
        assert middle & {round(float(s), 9) for s in result.s}
    even = reference_loops(arm, loop, entries[:3], BandOptions(tracking=Tracking.GRID))
    assert min(even[1]) > TIE_MARGIN


def test_threads_give_identical_results():
    arm, loop, entries = problem("kinova")
    args = (
        backend.native_arm(arm),
        backend.native_loop(loop),
        entries,
        backend.native_options(BandOptions()),
    )
    one, two = _native.solve_band(*args, 1), _native.solve_band(*args, 2)
    same = ("status", "message", "length_rad", "max_error", "integral_error", "newton_iterations")
    arrays = ("s", "q", "q_m", "x")
    for a, b in zip(one, two, strict=True):
        assert all(getattr(a, name) == getattr(b, name) for name in same)
        assert (a.band_steps, a.recovered_steps, a.fk_calls) == (
            b.band_steps,
            b.recovered_steps,
            b.fk_calls,
        )
        for name in arrays:
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        # each loop's CPU and wall seconds, measured on its own thread
        assert 0 <= a.cpu_seconds <= 10 * a.wall_seconds + 1e-3 and a.wall_seconds > 0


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
    assert native.s_max == pytest.approx(loop.s_max, rel=1e-15) and native.dim == loop.dim
    np.testing.assert_allclose(native.point(s), loop.point(s), rtol=0, atol=1e-12)
    start, end = native.point(np.array([0.0, native.s_max]))  # closed: x(s_max) = x(0)
    np.testing.assert_allclose(end, start, rtol=0, atol=1e-15)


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
        out = _native.newton_batch(
            backend.native_arm(arm),
            starts,
            targets,
            [np.asarray(a) for a in anchors],
            backend.native_newton_options(options),
            2,
        )
        Q, converged, errors, iterations = out.q, out.converged, out.errors, out.iterations
        for i in range(len(starts)):
            ref = newton_solve(arm, starts[i], targets[i], options, [a[i] for a in anchors])
            # an error within rounding of the tolerance may take one iteration more or less
            assert converged[i] == ref.converged and abs(iterations[i] - ref.iterations) <= 1, i
            np.testing.assert_allclose(Q[i], ref.q, rtol=0, atol=Q_TOL)
            if ref.converged:
                assert errors[i] < options.tolerance
            else:
                assert errors[i] == pytest.approx(ref.error, rel=1e-6, abs=1e-12)


@pytest.mark.parametrize("name", ["pend5", "arm22", "kinova"])
def test_newton_batch_agrees_with_the_reference_batch(name):
    arm, loop, entries = problem(name)
    rng = np.random.default_rng(5)
    starts = np.array([arm.random_configuration(rng) for _ in range(len(entries))])
    options = NewtonOptions(joint_limits=False)
    nat = solver.newton_batch(arm, starts, loop.start, options, (entries, entries))
    ref = reference.newton_solve_batch(arm, starts, loop.start, options, (entries, entries))
    np.testing.assert_array_equal(nat[1], ref[1])
    np.testing.assert_allclose(nat[0][ref[1]], ref[0][ref[1]], rtol=0, atol=Q_TOL)


# --- scores ----------------------------------------------------------------------------
@pytest.mark.parametrize("name", [*LOOPS, "pend5-circle"])
def test_scores_agree_with_the_reference(name):
    arm, loop, entries = problem(name) if name in LOOPS else problem(name, name)
    rng = np.random.default_rng(4)
    Q = np.vstack([entries, [arm.random_configuration(rng) for _ in range(500)]])
    Q[3] = np.nan  # non-finite rows are NaN rows
    if arm.is_vector_space and arm.kind.value == "xy":
        Q[4] = 0.0  # a stretched pendulum: d_min = 0, inf scores, never NaN
    ref, nat = reference.scores_at(arm, loop, Q), scores_at(arm, loop, Q)
    assert np.array_equal(np.isnan(ref), np.isnan(nat))
    assert np.array_equal(np.isinf(ref), np.isinf(nat))
    finite = np.isfinite(ref)
    np.testing.assert_allclose(nat[finite], ref[finite], rtol=SCORE_RTOL, atol=0)


# --- the boundary ----------------------------------------------------------------------
def test_built_against_the_running_pinocchio():
    assert _native.PINOCCHIO_VERSION == pin.__version__
    # every band stop reason, by name; "collision" is set by the collision layer after the band
    assert {s.name for s in _native.Status} == {s.name for s in StopReason} - {"COLLISION"}


def test_options_cross_the_boundary():
    options = BandOptions(
        criterion="integral", tolerance=2e-4, max_nodes=77, continuation=3, continuation_max=12
    ).without_limits()
    native = backend.native_options(replace(options, newton=replace(options.newton, max_step=None)))
    assert native.criterion is _native.Criterion.INTEGRAL
    assert native.tolerance == 2e-4 and native.max_nodes == 77
    assert native.continuation == 3 and native.continuation_max == 12
    assert backend.native_options(BandOptions.faithful()).continuation == 0
    assert backend.native_options(BandOptions.faithful()).tracking is _native.Tracking.GRID
    bound = backend.native_options(BandOptions(bound_points=3, bound_samples=9))
    assert (bound.tracking, bound.bound_points, bound.bound_samples) == (
        _native.Tracking.BOUND,
        3,
        9,
    )
    assert native.newton.joint_limits is False and native.newton.max_step is None
    native.newton.eta = 0.3  # nested options are edited in place
    assert native.newton.eta == 0.3
    with pytest.raises(ValueError):
        native.newton.max_iterations = 0
        native.validate()
    native.newton.max_iterations = 100
    native.continuation_max = 2  # below continuation = 3
    with pytest.raises(ValueError, match="continuation"):
        native.validate()


def test_every_option_field_crosses_by_name():
    # each Python field, set off its default, arrives in the native struct of the same name
    newton = NewtonOptions(tolerance=3e-9, max_iterations=7, xi=0.5, eta=0.2, eta_decay=0.25,
                           max_step=None, damping=2e-9, joint_limits=False)  # fmt: skip
    band = BandOptions(
        tolerance=5e-4, criterion="integral", newton=newton, max_nodes=99, points_per_segment=9,
        resolution=128, min_segment=2e-7, entry_tolerance=2e-3, continuation=2,
        continuation_max=8, tracking="grid", bound_points=3, bound_samples=17,
    )  # fmt: skip
    native = backend.native_options(band)
    for options, struct in ((band, native), (newton, native.newton)):
        for field in dataclasses.fields(options):
            value, crossed = getattr(options, field.name), getattr(struct, field.name)
            if isinstance(value, enum.Enum):
                assert crossed.name == value.name, field.name
            elif not dataclasses.is_dataclass(value):
                assert crossed == value, field.name


def test_a_field_without_a_native_twin_is_named():
    @dataclasses.dataclass(frozen=True)
    class Extra:
        tolerance: float = 1e-3
        unbound_option: int = 3

    with pytest.raises(RikError, match=r"Extra\.unbound_option has no field in the native"):
        backend.to_native(Extra(), _native.BandOptions())


def test_bad_inputs_raise():
    arm, loop, entries = problem("pend3")
    with pytest.raises(NativeInputError, match="Q0 must have shape"):
        _native.solve_band(
            backend.native_arm(arm), backend.native_loop(loop), entries[:, :2],
            backend.native_options(BandOptions()),
        )  # fmt: skip
    with pytest.raises(NativeInputError, match="frame id 10000"):
        _native.Arm(arm.model.saveToString(), 10_000, _native.TaskKind.XY, 0.1)
    with pytest.raises(NativeError):  # Pinocchio's own failure, through the one error path
        _native.Arm("not an archive", 0, _native.TaskKind.XY, 0.1)


def test_use_threads_caps_the_native_threads():
    import os

    assert backend.default_threads(1000) == (os.cpu_count() or 1)
    with backend.use_threads(1):
        assert backend.default_threads(1000) == 1
        with backend.use_threads(None):
            assert backend.default_threads(1000) == (os.cpu_count() or 1)
        assert backend.default_threads(1000) == 1
    assert backend.default_threads(0) == 1  # never zero threads


PUBLIC = ["rik_pin", *(f"rik_pin.{n}" for n in ("solver", "scores", "timing", "study", "job"))]


def test_no_public_function_takes_a_backend():
    """The library always runs the native core; its Python form is rik_pin.reference."""
    for module in map(importlib.import_module, PUBLIC):
        for name in module.__all__:
            value = getattr(module, name)
            if callable(value) and not isinstance(value, type):
                assert "backend" not in inspect.signature(value).parameters, (module, name)
    assert not hasattr(solver, "Backend")
    study = importlib.import_module("rik_pin.study")
    assert "backend" not in study.StudyOptions.__dataclass_fields__
