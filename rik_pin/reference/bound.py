"""The band's certified tracking check (``Tracking.BOUND``) in Python.

The readable form of ``segment_bound`` and ``acceleration_bound`` of ``native/src/band.cpp``
and ``native/src/arm.cpp``. A band segment between the nodes (s_a, q_a) and (s_b, q_b)
follows q(t) = interpolate(q_a, q_b, t) against the target x(s_a + t ds), t in [0, 1],
ds = s_b - s_a, with the residual r(t) = x(s_a + t ds) - k(q(t)) [m]. If C >= sup ||r''||
on a sub-interval [t_1, t_2] of width h on which r is smooth, then for t inside it

    ||r(t)|| <= ||chord(t)|| + ||r(t) - chord(t)|| <= max(||r_1||, ||r_2||) + C h^2 / 8,

since the chord between r_1 = r(t_1) and r_2 = r(t_2) has a convex norm, and r deviates
from it by at most C (t - t_1)(t_2 - t) / 2 <= C h^2 / 8 (the interpolation error in its
integral form, with a non-negative Green's function, holds for vectors). C is

    C = ds^2 kappa + C_k,

with kappa >= ||x''(s)|| the loop's curvature bound (0 on a polygon's edges, whose corners
are always sampled so that r is smooth between samples; 1/R on a circle) and C_k the bound of
:func:`acceleration_bound` on the tip's acceleration (a position task map projects p, which
keeps the bound).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..kinematics import Arm, TaskMapKind
from ..loops import CircleLoop, PolygonLoop, XLoop
from ..solver import BandOptions, Criterion, Tracking
from ..solver.tracking import TrackingError

#: A corner closer than this (in t) to a sample is not added as one.
SAME_T = 1e-12
#: Refinement aims the chord term C h^2 / 8 at this fraction of the margin.
AIM = 0.5


class ChainJoint(NamedTuple):
    """One joint supporting the tip frame: tangent and configuration index, kind, offset [m]."""

    v: int
    q: int
    revolute: bool
    offset: float


def chain(arm: Arm) -> list[ChainJoint] | None:
    """The joints supporting the tip frame, root first; None if one is not 1-dof R or P.

    Cached on the arm (a ``_cached`` key, left out of its pickled state).
    """
    if "_cached_bound_chain" not in arm.__dict__:
        arm.__dict__["_cached_bound_chain"] = _chain(arm)
    return arm.__dict__["_cached_bound_chain"]


def _chain(arm: Arm) -> list[ChainJoint] | None:
    model = arm.model
    out = []
    for j in model.supports[model.frames[arm.frame_id].parentJoint]:
        if j == 0:
            continue
        joint = model.joints[j]
        name = joint.shortname()
        revolute = joint.nv == 1 and name.startswith("JointModelR")
        prismatic = joint.nv == 1 and name.startswith("JointModelP")
        if not (revolute or prismatic):
            return None
        offset = float(np.linalg.norm(model.jointPlacements[j].translation))
        out.append(ChainJoint(joint.idx_v, joint.idx_q, revolute, offset))
    return out


def acceleration_bound(arm: Arm, q_a: np.ndarray, q_b: np.ndarray) -> float:
    """Upper bound C_k [m] on ||d^2 p / dt^2|| of the tip along interpolate(q_a, q_b, t).

    Every joint coordinate moves linearly in t (revolute, continuous and prismatic joints),
    v = difference(q_a, q_b), so p'' = sum_i sum_j v_i v_j H_ij with H_ij = d^2 p /
    dtheta_i dtheta_j. For i <= j along the chain, H_ij = a_i x (a_j x (p - o_j)) if both are
    revolute (rotating joint i turns everything beyond it rigidly about a_i), a_i x a_j if j
    is prismatic, and 0 if i is prismatic (a translation moves a_j and p - o_j rigidly), with
    unit axes a and joint origins o. Hence |H_ij| <= w_j when i is revolute, and

        C_k = sum_{i rev} |v_i| (|v_i| w_i + 2 sum_{j after i} |v_j| w_j),

    where w_j = 1 for a prismatic joint and for a revolute one the reach beyond it, w_j =
    sum_{k after j} (offset_k + travel_k) + |frame offset| >= |p - o_j| (offset_k the norm
    of joint k's placement in its parent, travel_k = max(|q_a[k]|, |q_b[k]|) for a prismatic
    joint k, its largest displacement on the segment).
    """
    joints = chain(arm)
    if joints is None:
        raise ValueError("the arm has a joint that is neither revolute nor prismatic")
    v = np.abs(arm.difference(q_a, q_b))
    reach = float(np.linalg.norm(arm.model.frames[arm.frame_id].placement.translation))
    after = bound = 0.0
    for joint in reversed(joints):  # tip to root: reach is w of the current joint
        speed = float(v[joint.v])
        if joint.revolute:
            bound += speed * (speed * reach + 2.0 * after)
            after += speed * reach
            reach += joint.offset
        else:
            after += speed
            reach += joint.offset + max(abs(q_a[joint.q]), abs(q_b[joint.q]))
    return bound


def curvature_bound(loop: XLoop) -> float:
    """Upper bound [1/m] on ||x''(s)|| between corners: 0 on a polygon, sqrt(lambda_max) / r.

    On a circle x'' = -(cos u + sin v) / r, whose norm is at most the square root of the
    largest eigenvalue of the Gram matrix of u and v over r (1 / r for orthonormal axes).
    """
    if isinstance(loop, PolygonLoop):
        return 0.0
    assert isinstance(loop, CircleLoop)
    u, v = np.array(loop.u), np.array(loop.v)
    uu, vv, uv = float(u @ u), float(v @ v), float(u @ v)
    largest = 0.5 * (uu + vv) + math.sqrt(0.25 * (uu - vv) * (uu - vv) + uv * uv)
    return math.sqrt(largest) / loop.radius


def corners(loop: XLoop, s_a: float, s_b: float) -> list[float]:
    """The polygon's vertex parameters s strictly inside (s_a, s_b), in order."""
    if not isinstance(loop, PolygonLoop):
        return []
    if "_cached_corners" not in loop.__dict__:
        closed = np.vstack([loop.vertex_array, loop.vertex_array[:1]])
        cumulative = np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))[:-1]
        loop.__dict__["_cached_corners"] = [float(s) for s in cumulative]
    return [s for s in loop.__dict__["_cached_corners"] if s_a < s < s_b]


def uses_bound(arm: Arm, loop: XLoop, options: BandOptions) -> bool:
    """Whether the band runs ``Tracking.BOUND`` (else it uses the grid).

    It needs the MAX criterion, a position task map on a revolute/prismatic chain, and a
    polygon or circle loop.
    """
    return (
        options.tracking is Tracking.BOUND
        and options.criterion is Criterion.MAX
        and arm.kind is not TaskMapKind.POSE
        and isinstance(loop, (PolygonLoop, CircleLoop))
        and chain(arm) is not None
    )


def _errors(
    arm: Arm, loop: XLoop, s_a: float, ds: float, q_a: np.ndarray, q_b: np.ndarray, ts: list[float]
) -> list[float]:
    t = np.array(ts)
    return [
        float(e)
        for e in arm.tracking_errors(arm.interpolate_batch(q_a, q_b, t), loop.point(s_a + t * ds))
    ]


def _gap(value: float, threshold: float) -> float:
    """Relative gap of one float comparison (0: a tie)."""
    return abs(value - threshold) / threshold if threshold else math.inf


def segment_bound(
    arm: Arm,
    loop: XLoop,
    options: BandOptions,
    s_a: float,
    q_a: np.ndarray,
    e_a: float,
    s_b: float,
    q_b: np.ndarray,
    e_b: float,
) -> tuple[TrackingError, int, float]:
    """The BOUND check of one segment, given the node errors e_a, e_b [m].

    Samples: ``bound_points`` equal steps and the corners inside. If they are all within
    tolerance, each sub-interval whose bound max(e_1, e_2) + C h^2 / 8 exceeds it is cut into
    ceil(h sqrt(C / (8 AIM margin))) (at least 2) equal pieces, margin = tolerance - max(e_1,
    e_2), and checked again (left to right), until every bound is within tolerance, or a new
    sample exceeds it (sampling stops there), or the samples would pass ``bound_samples``
    or a piece ``min_segment`` in s (the segment then stays above tolerance).

    Returns:
        (largest sub-interval bound, s of the worst inner sample, trapezoid integral), the
        tip placements evaluated, and how close the rule's own float decisions came to going
        the other way, relative (the worst inner sample against the next, each comparison
        with the tolerance, each ceil).
    """
    tol = options.tolerance
    ds = s_b - s_a
    C = ds * ds * curvature_bound(loop) + acceleration_bound(arm, q_a, q_b)
    n = options.bound_points
    ts = [k / n for k in range(n)] + [1.0]
    for corner in corners(loop, s_a, s_b):
        t = (corner - s_a) / ds
        at = int(np.searchsorted(ts, t, side="right"))
        if at < len(ts) and t - ts[at - 1] > SAME_T and ts[at] - t > SAME_T:
            ts.insert(at, t)
    es = [e_a, *_errors(arm, loop, s_a, ds, q_a, q_b, ts[1:-1]), e_b]
    calls = len(ts) - 2
    gaps = [_gap(e, tol) for e in es]
    failed = not all(e <= tol for e in es)
    i = 0
    while not failed and i + 1 < len(ts):
        h, top = ts[i + 1] - ts[i], max(es[i], es[i + 1])
        gaps.append(_gap(top + C * h * h / 8, tol))
        if top + C * h * h / 8 <= tol:
            i += 1
            continue
        want = h * math.sqrt(C / (8 * AIM * (tol - top))) if tol > top else math.inf
        if not want < options.bound_samples:
            break
        pieces = max(2, math.ceil(want))
        if want > 1.5:  # the ceil would go the other way at an integer
            gaps.append(abs(want - round(want)) / want)
        if len(ts) + pieces - 1 > options.bound_samples or h / pieces * ds < options.min_segment:
            break
        new_t = [ts[i] + (j / pieces) * h for j in range(1, pieces)]
        new_e = _errors(arm, loop, s_a, ds, q_a, q_b, new_t)
        for j, e in enumerate(new_e):  # stop at the first sample above tolerance
            ts.insert(i + 1 + j, new_t[j])
            es.insert(i + 1 + j, e)
            calls += 1
            gaps.append(_gap(e, tol))
            if not e <= tol:
                failed = True
                break
    widths = np.diff(ts)
    pairs = np.maximum(es[:-1], es[1:])
    bounds = pairs + C * widths * widths / 8
    bound = float(np.nan) if np.isnan(bounds).any() else float(bounds.max())
    integral = float(np.sum(0.5 * (np.array(es[:-1]) + np.array(es[1:])) * widths)) * ds
    inner = np.array(es[1:-1])
    best = int(np.argmax(inner)) + 1  # the first largest, or the first NaN
    if len(inner) > 1 and inner.max() > 0:
        top, second = np.sort(inner)[::-1][:2]
        gaps.append((top - second) / top)
    return TrackingError(bound, s_a + ts[best] * ds, integral), calls, min(gaps)
