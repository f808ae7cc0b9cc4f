"""The vectorised spline refinement against a straightforward reference: scipy's periodic
CubicSpline, per-point Python FK and loop points, one Newton batch per round (the committed
algorithm before the refinement was vectorised): the same nodes and the same spline."""

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import rik_pin as rk
from rik_pin.solver.native import newton_batch
from rik_pin.timing import smooth_loop

CASES = ["pend5_case", "ur5_case", "panda_case", "kinova_case"]


def reference_smooth_loop(arm, loop, qloop, options=None, points=16):
    """(s, q, scipy spline of p - ramp, winding, inserted) by the unvectorised algorithm."""
    options = rk.BandOptions() if options is None else options
    s = list(np.asarray(qloop.s, dtype=float))
    q = [np.asarray(row, dtype=float) for row in qloop.q]
    ts = np.linspace(0.0, 1.0, points + 1)[1:-1]
    while True:
        nodes, Q = np.array(s), np.array(q)
        p = [arm.difference(arm.neutral(), Q[0])]
        for a, b in zip(Q[:-1], Q[1:], strict=True):
            p.append(p[-1] + arm.difference(a, b))
        p = np.array(p)
        winding = p[-1] - p[0]
        spline = CubicSpline(
            nodes, p - np.outer(nodes / nodes[-1], winding), axis=0, bc_type="periodic"
        )
        grid = (nodes[:-1, None] + ts[None, :] * np.diff(nodes)[:, None]).ravel()
        p_grid = spline(grid) + np.outer(grid / nodes[-1], winding)
        configs = np.array([arm.integrate(arm.neutral(), row) for row in p_grid])
        errors = np.array(
            [
                np.linalg.norm(arm.residual(c, x))
                for c, x in zip(configs, loop.point(grid), strict=True)
            ]
        ).reshape(len(nodes) - 1, len(ts))
        k = np.argmax(errors, axis=1)
        rows = np.arange(len(k))
        worst, s_at = errors[rows, k], grid.reshape(errors.shape)[rows, k]
        if worst.max() <= options.tolerance:
            return nodes, Q, spline, winding, len(s) - len(qloop.s)
        bad = np.flatnonzero(
            (worst > options.tolerance)
            & (worst >= np.roll(worst, 1))
            & (worst >= np.roll(worst, -1))
        )
        starts = configs.reshape(len(nodes) - 1, len(ts), -1)[bad, k[bad]]
        found, converged, _ = newton_batch(
            arm, starts, loop.point(s_at[bad]), options.newton, (Q[bad], Q[bad + 1]), threads=1
        )
        assert np.all(converged)
        for j, s_star, q_star in reversed(list(zip(bad, s_at[bad], found, strict=True))):
            s.insert(int(j) + 1, float(s_star))
            q.insert(int(j) + 1, np.asarray(q_star))


@pytest.mark.parametrize("case", CASES)
def test_smooth_loop_gives_the_reference_nodes_and_spline(case, request):
    arm, loop, qloop = request.getfixturevalue(case)
    smooth = smooth_loop(arm, loop, qloop)
    nodes, Q, spline, winding, inserted = reference_smooth_loop(arm, loop, qloop)
    assert smooth.inserted == inserted > 0
    assert np.max(np.abs(smooth.spline.s - nodes)) <= 1e-12
    assert np.max(np.abs(smooth.q - Q)) <= 1e-10
    s = np.linspace(-0.5, loop.s_max + 0.5, 997)
    scale = max(1.0, float(np.abs(spline.c).max()))
    assert np.max(np.abs(smooth.spline._spline.c - spline.c)) <= 1e-12 * scale
    for order in range(3):
        ours = smooth.spline(s, order)
        theirs = spline(s, order) + (np.outer(s / nodes[-1], winding) if order == 0 else 0)
        if order == 1:
            theirs = theirs + winding / nodes[-1]
        assert np.max(np.abs(ours - theirs)) <= 1e-12 * max(1.0, np.abs(theirs).max()), order


def test_vectorised_log3_matches_pinocchio():
    import pinocchio as pin

    from rik_pin.timing.spline import _log3_batch

    rng = np.random.default_rng(3)
    angles = np.concatenate([10.0 ** rng.uniform(-9, 0, 200), rng.uniform(0, np.pi, 100)])
    angles = np.concatenate([angles, np.pi - 10.0 ** rng.uniform(-8, -2, 50), [0.0, np.pi]])
    axes = rng.normal(size=(len(angles), 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    R = np.array([pin.exp3(a * w) for a, w in zip(angles, axes, strict=True)])
    ours = _log3_batch(R)
    theirs = np.array([pin.log3(r) for r in R])
    # near pi the axis sign is ambiguous; compare the rotations they give back there
    back = np.array([pin.exp3(v) for v in ours])
    assert np.max(np.abs(back - R)) <= 1e-12
    ordinary = angles < np.pi - 1e-2
    assert np.max(np.abs(ours[ordinary] - theirs[ordinary])) <= 1e-13


#: Native against Python refinement: nodes (the same grid points, so up to rounding of the
#: grid formula), configurations (Newton stops anywhere within its 1e-10 m: on the redundant
#: pend5 the two Newtons end up to ~4e-10 rad apart in the null space) [rad], errors [m].
S_TOL, Q_TOL, ERROR_TOL = 1e-12, 1e-8, 1e-8


def assert_same_refinement(native, python):
    """The native refinement picks the reference's nodes and its spline to within rounding."""
    assert native.inserted == python.inserted
    assert native.spline.s.shape == python.spline.s.shape
    assert np.max(np.abs(native.spline.s - python.spline.s)) <= S_TOL
    assert np.max(np.abs(native.q - python.q)) <= Q_TOL
    assert np.max(np.abs(native.spline.p - python.spline.p)) <= Q_TOL
    s = np.linspace(0.0, python.spline.s_max, 997)
    for order in range(3):  # one spline of nearby nodes: close values; p'' scales by 1/h²
        scale = max(1.0, float(np.abs(python.spline(s, order)).max()))
        assert np.max(np.abs(native.spline(s, order) - python.spline(s, order))) <= Q_TOL * scale
    assert native.max_error == pytest.approx(python.max_error, abs=ERROR_TOL)
    assert native.s_at_max == pytest.approx(python.s_at_max, abs=S_TOL)
    assert native.limit_excess == pytest.approx(python.limit_excess, abs=Q_TOL)


@pytest.mark.parametrize("case", CASES)
def test_native_refinement_gives_the_python_reference_nodes(case, request):
    """The native core repeats scipy's slope solve (LAPACK gtsv's elimination) and numpy's
    evaluation operation by operation, and the Python reference (Pinocchio's Python FK, the
    loop's own points, the Python Newton) inserts the same nodes: pend5's out-and-back line
    ties segments 0 and 15 at the seam to rounding, and that tie does not flip."""
    from rik_pin.reference import smooth_loop_reference

    arm, loop, qloop = request.getfixturevalue(case)
    native = smooth_loop(arm, loop, qloop)
    python = smooth_loop_reference(arm, loop, qloop)
    assert native.inserted > 0
    assert_same_refinement(native, python)


def test_batched_refinement_over_threads_is_the_single_one(pend5, pend5_candidates):
    from rik_pin.timing.spline import smooth_loops

    loop, candidates = pend5_candidates
    converged = [c for c in candidates if c.converged]
    assert len(converged) >= 2
    batched = smooth_loops(pend5, loop, converged, threads=4)
    for qloop, (smooth, seconds) in zip(converged, batched, strict=True):
        single = smooth_loop(pend5, loop, qloop)
        assert seconds > 0
        assert np.array_equal(smooth.spline.s, single.spline.s)
        assert np.array_equal(smooth.q, single.q)
        assert np.array_equal(smooth.spline._spline.c, single.spline._spline.c)


def test_native_refinement_reports_exhaustion_as_the_python_one(pend5_case):
    from rik_pin.errors import SplineTrackingError
    from rik_pin.reference import smooth_loop_reference

    arm, loop, qloop = pend5_case
    messages = []
    for refine in (smooth_loop, smooth_loop_reference):
        with pytest.raises(SplineTrackingError, match="inserted nodes") as error:
            refine(arm, loop, qloop, max_inserted=1)
        messages.append(str(error.value))
    assert messages[0] == messages[1]


@pytest.mark.parametrize(
    ("name", "task_map"),
    [("pend5", None), ("arm22", None), ("ur5", None), ("panda", None), ("kinova", None),
     ("panda", "pose")],
)  # fmt: skip
def test_error_weights_bound_how_far_the_tracking_error_moves(name, task_map):
    """|e(q + dq) - e(q)| <= sum_i w_i |dq_i| for any target: what lets the refinement skip
    the kinematics of a segment the last insertion barely moved."""
    from rik_pin.solver.native import native_arm

    arm = rk.load_robot(name, task_map=task_map)
    w = np.asarray(native_arm(arm).error_weights)
    assert w.shape == (arm.nv,) and np.all(w >= 0) and np.all(np.isfinite(w))
    rng = np.random.default_rng(12)
    tightest = 0.0
    for scale in (1e-4, 1e-2, 0.3):
        for _ in range(200):
            q = arm.random_configuration(rng)
            dq = rng.normal(size=arm.nv) * scale
            target = arm.fk(arm.random_configuration(rng))
            moved = abs(
                np.linalg.norm(arm.residual(arm.integrate(q, dq), target))
                - np.linalg.norm(arm.residual(q, target))
            )
            bound = float(w @ np.abs(dq))
            assert moved <= bound * (1 + 1e-9) + 1e-15
            tightest = max(tightest, moved / bound)
    assert tightest > 0.05  # the bound is not vacuous: some motions come near it


def test_certified_segments_leave_the_reference_nodes_on_many_loops(pend5, pend5_candidates):
    """Segments settled by the bound (no kinematics) give the nodes, spline and largest
    error of the reference, which evaluates every segment on every round."""
    from rik_pin.reference import smooth_loop_reference
    from rik_pin.solver.native import native_arm, native_loop, native_module, native_newton_options

    loop, candidates = pend5_candidates
    converged = [c for c in candidates if c.converged][:12]
    options = rk.BandOptions()
    results = native_module().smooth_loop_batch(
        native_arm(pend5), native_loop(loop), [c.s for c in converged], [c.q for c in converged],
        options.tolerance, native_newton_options(options.newton), 16, 200, 1,
    )  # fmt: skip
    assert sum(r.certified for r in results) > 0  # the bound settled some segment checks
    for qloop, result in zip(converged, results, strict=True):
        python = smooth_loop_reference(pend5, loop, qloop)
        assert result.s.shape == python.spline.s.shape
        assert np.max(np.abs(result.s - python.spline.s)) <= S_TOL
        assert np.max(np.abs(result.q - python.q)) <= Q_TOL
        assert result.max_error == pytest.approx(python.max_error, abs=ERROR_TOL)
        assert result.s_at_max == pytest.approx(python.s_at_max, abs=S_TOL)
