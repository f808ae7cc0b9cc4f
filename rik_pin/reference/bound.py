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

The pose task map's residual (p* - p, w log3(R* R^T)) has a norm sqrt(|p* - p|^2 + w^2
phi^2), phi the angle of the rotation error. Its position part is bounded as above; the
rotation part through the chordal distance c = ||g - I||_F = 2 sqrt(2) sin(phi / 2) of
g(t) = R*(s(t))^T R(q(t)), a smooth matrix function of t to which the same chord argument
applies with C_R >= sup ||g''||_F (:func:`rotation_bound`), and phi <= 2 asin(c_bound /
(2 sqrt 2)) since the angle grows with c. A pose loop's keyframes are corners too.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..kinematics import Arm, TaskMapKind
from ..loops import CircleLoop, PolygonLoop, PoseLoop, XLoop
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


def rotation_bound(arm: Arm, q_a: np.ndarray, q_b: np.ndarray) -> tuple[float, float]:
    """(V, W) [rad] of the tip rotation along interpolate(q_a, q_b, t).

    The tip's angular velocity is omega = sum_{i rev} a_i v_i, so |omega| <= V = sum_{i rev}
    |v_i|; each axis turns with the joints before it (a_i' = omega_{<i} x a_i), so |omega'|
    <= W = sum_{i rev} |v_i| sum_{j rev before i} |v_j|. With the target turning at a
    constant world rate omega_A (|omega_A| <= ds Omega, :func:`angular_rate_bound`) and g =
    A^T B: g' = A^T [omega] B with omega = omega_B - omega_A, g'' = A^T (-[omega_A][omega] +
    [omega'] + [omega][omega_B]) B, and ||[a]||_F = sqrt(2) |a| gives ||g''||_F <= C_R =
    sqrt(2) ((ds Omega + V)^2 + W).
    """
    joints = chain(arm)
    if joints is None:
        raise ValueError("the arm has a joint that is neither revolute nor prismatic")
    v = np.abs(arm.difference(q_a, q_b))
    V = W = 0.0
    for joint in joints:  # root first: V is the sum before this joint
        if joint.revolute:
            W += float(v[joint.v]) * V
            V += float(v[joint.v])
    return V, W


def angular_rate_bound(loop: XLoop) -> float:
    """A pose loop's largest angular rate [rad/m] between keyframes; 0 for other loops."""
    if not isinstance(loop, PoseLoop):
        return 0.0
    closed_s = [*loop.keyframe_s, loop.s_max]
    rotations = [np.array(r).reshape(3, 3) for r in loop.keyframe_rotations]
    rotations.append(rotations[0])
    return max(
        float(np.linalg.norm(pin.log3(rotations[k].T @ rotations[k + 1])))
        / (closed_s[k + 1] - closed_s[k])
        for k in range(len(loop.keyframe_s))
    )


def curvature_bound(loop: XLoop) -> float:
    """Upper bound [1/m] on ||x''(s)|| between corners: 0 on a polygon, sqrt(lambda_max) / r.

    On a circle x'' = -(cos u + sin v) / r, whose norm is at most the square root of the
    largest eigenvalue of the Gram matrix of u and v over r (1 / r for orthonormal axes).
    """
    if isinstance(loop, PoseLoop):
        return curvature_bound(loop.position)
    if isinstance(loop, PolygonLoop):
        return 0.0
    assert isinstance(loop, CircleLoop)
    u, v = np.array(loop.u), np.array(loop.v)
    uu, vv, uv = float(u @ u), float(v @ v), float(u @ v)
    largest = 0.5 * (uu + vv) + math.sqrt(0.25 * (uu - vv) * (uu - vv) + uv * uv)
    return math.sqrt(largest) / loop.radius


def corners(loop: XLoop, s_a: float, s_b: float) -> list[float]:
    """The corners strictly inside (s_a, s_b): a polygon's vertices, then pose keyframes.

    Each in increasing s (a pose loop's position corners first, then its keyframes).
    """
    if isinstance(loop, PoseLoop):
        keys = [s for s in loop.keyframe_s[1:] if s_a < s < s_b]
        return corners(loop.position, s_a, s_b) + keys
    if not isinstance(loop, PolygonLoop):
        return []
    if "_cached_corners" not in loop.__dict__:
        closed = np.vstack([loop.vertex_array, loop.vertex_array[:1]])
        cumulative = np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))[:-1]
        loop.__dict__["_cached_corners"] = [float(s) for s in cumulative]
    return [s for s in loop.__dict__["_cached_corners"] if s_a < s < s_b]


def uses_bound(arm: Arm, loop: XLoop, options: BandOptions) -> bool:
    """Whether the band runs ``Tracking.BOUND`` (else it uses the grid).

    It needs the MAX criterion, a revolute/prismatic chain, and a polygon or circle loop
    (or a pose loop on one).
    """
    position = loop.position if isinstance(loop, PoseLoop) else loop
    return (
        options.tracking is Tracking.BOUND
        and options.criterion is Criterion.MAX
        and isinstance(position, (PolygonLoop, CircleLoop))
        and chain(arm) is not None
    )


class Sample(NamedTuple):
    """Residual norms at one sample [m].

    e = ||x(s) - k(q)||, its position part p, and for a pose the chordal distance c =
    ||R*^T R - I||_F of the rotation error (else 0).
    """

    e: float
    p: float
    c: float


def samples(arm: Arm, loop: XLoop, s: np.ndarray, configurations: np.ndarray) -> list[Sample]:
    """:class:`Sample` of each configuration (N, nq) at its loop parameter s (N,)."""
    targets = loop.point(s)
    translations, rotations, _ = arm.placements_batch(configurations)
    residuals = arm.task_map.residuals(translations, rotations, targets)
    e = np.sqrt(np.einsum("ni,ni->n", residuals, residuals))
    if arm.kind is not TaskMapKind.POSE:
        return [Sample(float(x), float(x), 0.0) for x in e]
    assert rotations is not None
    p = np.linalg.norm(residuals[:, :3], axis=1)
    wanted = targets[:, 3:].reshape(-1, 3, 3)
    c = np.linalg.norm(np.transpose(wanted, (0, 2, 1)) @ rotations - np.eye(3), axis=(1, 2))
    return [Sample(float(x), float(y), float(z)) for x, y, z in zip(e, p, c, strict=True)]


def _sampled(
    arm: Arm, loop: XLoop, s_a: float, ds: float, q_a: np.ndarray, q_b: np.ndarray, ts: list[float]
) -> list[Sample]:
    t = np.array(ts)
    return samples(arm, loop, s_a + t * ds, arm.interpolate_batch(q_a, q_b, t))


class Curvature(NamedTuple):
    """C_p [m] and, for a pose, C_R of one segment (see :func:`interval_bound`)."""

    position: float
    rotation: float
    pose: bool
    weight: float


def interval_bound(a: Sample, b: Sample, h: float, C: Curvature) -> float:
    """Bound [m] on the error inside a sub-interval of width h between samples a, b.

    Position: bp = max(p_a, p_b) + C_p h^2 / 8; pose: also cb = max(c_a, c_b) + C_R h^2 / 8,
    phi_b = 2 asin(min(1, cb / (2 sqrt 2))), and the bound sqrt(bp^2 + w^2 phi_b^2).
    """
    bp = max(a.p, b.p) + C.position * h * h / 8
    if not C.pose:
        return bp
    cb = max(a.c, b.c) + C.rotation * h * h / 8
    phi = 2 * math.asin(min(1.0, cb / (2 * math.sqrt(2.0))))
    return math.sqrt(bp * bp + C.weight * C.weight * phi * phi)


def _gap(value: float, threshold: float) -> float:
    """Relative gap of one float comparison (0: a tie)."""
    return abs(value - threshold) / threshold if threshold else math.inf


def segment_bound(
    arm: Arm,
    loop: XLoop,
    options: BandOptions,
    s_a: float,
    q_a: np.ndarray,
    e_a: Sample,
    s_b: float,
    q_b: np.ndarray,
    e_b: Sample,
) -> tuple[TrackingError, int, float]:
    """The BOUND check of one segment, given the node samples e_a, e_b.

    Samples: ``bound_points`` equal steps and the corners inside. If they are all within
    tolerance, each sub-interval whose bound (:func:`interval_bound`) exceeds it is cut into
    ceil(h sqrt(C / (8 AIM margin))) (at least 2) equal pieces, C = C_p + w C_R / sqrt(2) and
    margin = tolerance - max(e_1, e_2), and checked again (left to right), until every
    bound is within tolerance, or a new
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
    pose = arm.kind is TaskMapKind.POSE
    C = Curvature(
        ds * ds * curvature_bound(loop) + acceleration_bound(arm, q_a, q_b), 0.0, pose,
        arm.orientation_weight,
    )  # fmt: skip
    step = C.position
    if pose:
        V, W = rotation_bound(arm, q_a, q_b)
        turn = ds * angular_rate_bound(loop) + V
        C = C._replace(rotation=math.sqrt(2.0) * (turn * turn + W))
        step += C.weight * C.rotation / math.sqrt(2.0)
    n = options.bound_points
    ts = [k / n for k in range(n)] + [1.0]
    for corner in corners(loop, s_a, s_b):
        t = (corner - s_a) / ds
        at = int(np.searchsorted(ts, t, side="right"))
        if at < len(ts) and t - ts[at - 1] > SAME_T and ts[at] - t > SAME_T:
            ts.insert(at, t)
    got = [e_a, *_sampled(arm, loop, s_a, ds, q_a, q_b, ts[1:-1]), e_b]
    calls = len(ts) - 2
    gaps = [_gap(g.e, tol) for g in got]
    failed = not all(g.e <= tol for g in got)
    i = 0
    while not failed and i + 1 < len(ts):
        h, top = ts[i + 1] - ts[i], max(got[i].e, got[i + 1].e)
        bound = interval_bound(got[i], got[i + 1], h, C)
        gaps.append(_gap(bound, tol))
        if bound <= tol:
            i += 1
            continue
        want = h * math.sqrt(step / (8 * AIM * (tol - top))) if tol > top else math.inf
        if not want < options.bound_samples:
            break
        pieces = max(2, math.ceil(want))
        if want > 1.5:  # the ceil would go the other way at an integer
            gaps.append(abs(want - round(want)) / want)
        if len(ts) + pieces - 1 > options.bound_samples or h / pieces * ds < options.min_segment:
            break
        new_t = [ts[i] + (j / pieces) * h for j in range(1, pieces)]
        for j, g in enumerate(_sampled(arm, loop, s_a, ds, q_a, q_b, new_t)):
            ts.insert(i + 1 + j, new_t[j])  # stop at the first sample above tolerance
            got.insert(i + 1 + j, g)
            calls += 1
            gaps.append(_gap(g.e, tol))
            if not g.e <= tol:
                failed = True
                break
    es = [g.e for g in got]
    widths = np.diff(ts)
    bounds = [interval_bound(got[k], got[k + 1], widths[k], C) for k in range(len(widths))]
    bound = float(np.nan) if np.isnan(es).any() else max(bounds)
    integral = float(np.sum(0.5 * (np.array(es[:-1]) + np.array(es[1:])) * widths)) * ds
    inner = np.array(es[1:-1])
    best = int(np.argmax(inner)) + 1  # the first largest, or the first NaN
    if len(inner) > 1 and inner.max() > 0:
        top, second = np.sort(inner)[::-1][:2]
        gaps.append((top - second) / top)
    return TrackingError(bound, s_a + ts[best] * ds, integral), calls, min(gaps)
