"""
Native core of rik_pin: band solver, Newton, Jacobian scores, spline refinement and TOPP-RA on Pinocchio's C++ API
"""

from collections.abc import Sequence
import enum
from typing import Annotated

import numpy
from numpy.typing import NDArray


PINOCCHIO_VERSION: str = '4.1.0'

EIGEN_VERSION: str = '3.4.1'

BOOST_VERSION: int = 109000

class TaskKind(enum.Enum):
    """
    The task map: XY (planar position), XYZ (position), POSE (position and rotation).
    """

    XY = 0

    XYZ = 1

    POSE = 2

class Arm:
    """A Pinocchio model with its tip frame and task map."""

    def __init__(self, serialized_model: str, frame_id: int, task_kind: TaskKind, orientation_weight: float = 0.1) -> None:
        """
        Arm(model.saveToString(), frame_id, task_kind, orientation_weight [m/rad])
        """

    @property
    def nq(self) -> int: ...

    @property
    def nv(self) -> int: ...

    @property
    def m(self) -> int: ...

    @property
    def target_size(self) -> int: ...

    @property
    def frame_id(self) -> int: ...

    @property
    def task_kind(self) -> TaskKind: ...

    @property
    def orientation_weight(self) -> float: ...

    @property
    def is_vector_space(self) -> bool: ...

    @property
    def error_weights(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """(nv,) w with |e(q + dq) - e(q)| <= sum_i w_i |dq_i| [m]."""

    @property
    def bounded_joints(self) -> list[str]: ...

    @property
    def has_acceleration_bound(self) -> bool: ...

    def acceleration_bound(self, q_a: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], q_b: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> float:
        """
        Upper bound [m] on ||d^2 p / dt^2|| of the tip along interpolate(q_a, q_b, t), t in [0, 1].
        """

    def rotation_bound(self, q_a: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], q_b: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> float:
        """
        Upper bound on ||d^2 R / dt^2||_F of the tip rotation along interpolate(q_a, q_b, t): sqrt(2) (V^2 + W).
        """

class Loop:
    """
    An X-loop by arc length: polygon or circle, optionally with orientation.
    """

    @staticmethod
    def polygon(vertices: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)]) -> Loop:
        """
        Closed polygon through vertices (K, d) at unit speed, x(0) = vertices[0].
        """

    @staticmethod
    def circle(center: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], radius: float, u: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], v: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> Loop:
        """Circle c + r (cos(s/r) u + sin(s/r) v)."""

    @staticmethod
    def pose(position: Loop, keyframe_s: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], keyframe_rotations: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)]) -> Loop:
        """
        Pose loop: a 3-D position loop with keyframes s (K,) and rotations (K, 9) row by row.
        """

    @property
    def s_max(self) -> float: ...

    @property
    def dim(self) -> int: ...

    @property
    def is_pose(self) -> bool: ...

    @property
    def curvature_bound(self) -> float: ...

    @property
    def angular_rate_bound(self) -> float: ...

    def point(self, s: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')]:
        """Points x(s), shape (len(s), dim)."""

class Placements:
    """Tip placements of N configurations."""

    @property
    def translations(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')]:
        """(N, 3) [m]"""

    @property
    def rotations(self) -> NDArray[numpy.float64]:
        """(N, 3, 3)"""

def fk_batch(arm: Arm, Q: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], threads: int = 1) -> Placements:
    """
    Tip placements at configurations Q (N, nq), over `threads` threads (0: one per core).
    """

class Status(enum.Enum):
    """Why the band stopped: rik_pin.solver.StopReason by member name."""

    CONVERGED = 0

    JOINT_LIMITS = 1

    NEWTON_FAILED = 2

    NODE_CAP = 3

    REJECTED = 4

    STALLED = 5

class Criterion(enum.Enum):
    """The band's stopping rule: MAX or INTEGRAL tracking error."""

    MAX = 0

    INTEGRAL = 1

class Tracking(enum.Enum):
    """How a segment's tracking error is checked: BOUND or GRID."""

    BOUND = 0

    GRID = 1

class NewtonOptions:
    """The fields of rik_pin.solver.NewtonOptions."""

    def __init__(self) -> None: ...

    @property
    def tolerance(self) -> float: ...

    @tolerance.setter
    def tolerance(self, arg: float, /) -> None: ...

    @property
    def max_iterations(self) -> int: ...

    @max_iterations.setter
    def max_iterations(self, arg: int, /) -> None: ...

    @property
    def xi(self) -> float: ...

    @xi.setter
    def xi(self, arg: float, /) -> None: ...

    @property
    def eta(self) -> float: ...

    @eta.setter
    def eta(self, arg: float, /) -> None: ...

    @property
    def eta_decay(self) -> float: ...

    @eta_decay.setter
    def eta_decay(self, arg: float, /) -> None: ...

    @property
    def max_step(self) -> float | None: ...

    @max_step.setter
    def max_step(self, arg: float | None, /) -> None: ...

    @property
    def damping(self) -> float: ...

    @damping.setter
    def damping(self, arg: float, /) -> None: ...

    @property
    def joint_limits(self) -> bool: ...

    @joint_limits.setter
    def joint_limits(self, arg: bool, /) -> None: ...

    def validate(self) -> None: ...

class BandOptions:
    """The fields of rik_pin.solver.BandOptions, Newton's nested."""

    def __init__(self) -> None: ...

    @property
    def tolerance(self) -> float: ...

    @tolerance.setter
    def tolerance(self, arg: float, /) -> None: ...

    @property
    def criterion(self) -> Criterion: ...

    @criterion.setter
    def criterion(self, arg: Criterion, /) -> None: ...

    @property
    def newton(self) -> NewtonOptions: ...

    @newton.setter
    def newton(self, arg: NewtonOptions, /) -> None: ...

    @property
    def max_nodes(self) -> int: ...

    @max_nodes.setter
    def max_nodes(self, arg: int, /) -> None: ...

    @property
    def points_per_segment(self) -> int: ...

    @points_per_segment.setter
    def points_per_segment(self, arg: int, /) -> None: ...

    @property
    def resolution(self) -> int: ...

    @resolution.setter
    def resolution(self, arg: int, /) -> None: ...

    @property
    def min_segment(self) -> float: ...

    @min_segment.setter
    def min_segment(self, arg: float, /) -> None: ...

    @property
    def entry_tolerance(self) -> float: ...

    @entry_tolerance.setter
    def entry_tolerance(self, arg: float, /) -> None: ...

    @property
    def continuation(self) -> int: ...

    @continuation.setter
    def continuation(self, arg: int, /) -> None: ...

    @property
    def continuation_max(self) -> int: ...

    @continuation_max.setter
    def continuation_max(self, arg: int, /) -> None: ...

    @property
    def tracking(self) -> Tracking: ...

    @tracking.setter
    def tracking(self, arg: Tracking, /) -> None: ...

    @property
    def bound_points(self) -> int: ...

    @bound_points.setter
    def bound_points(self, arg: int, /) -> None: ...

    @property
    def bound_samples(self) -> int: ...

    @bound_samples.setter
    def bound_samples(self, arg: int, /) -> None: ...

    def validate(self) -> None: ...

class BandResult:
    """One solved band: the Q-loop's nodes, its length and why it stopped."""

    @property
    def status(self) -> Status: ...

    @property
    def message(self) -> str: ...

    @property
    def s(self) -> NDArray[numpy.float64]:
        """(K,) node s [m]"""

    @property
    def q(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')]:
        """(K, nq) node configurations"""

    @property
    def x(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')]:
        """(K, target_size) loop points at the nodes"""

    @property
    def length_rad(self) -> float: ...

    @property
    def max_error(self) -> float: ...

    @property
    def integral_error(self) -> float: ...

    @property
    def newton_iterations(self) -> int: ...

    @property
    def band_steps(self) -> int: ...

    @property
    def recovered_steps(self) -> int: ...

    @property
    def fk_calls(self) -> int:
        """tip placements evaluated by the tracking check"""

    @property
    def q_m(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """(nq,) the first band node, NaN if no step was taken"""

    @property
    def cpu_seconds(self) -> float:
        """its thread's CPU time of this solve [s]"""

    @property
    def wall_seconds(self) -> float:
        """steady wall time of this solve [s]"""

class NewtonBatch:
    """N Newton runs."""

    @property
    def q(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')]:
        """(N, nq) final configurations"""

    @property
    def converged(self) -> Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C')]:
        """(N,)"""

    @property
    def errors(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """(N,) final residual norms [m]"""

    @property
    def iterations(self) -> Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C')]:
        """(N,)"""

def solve_band(arm: Arm, loop: Loop, Q0: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], options: BandOptions, threads: int = 1) -> list[BandResult]:
    """
    Solve the band from each entry Q0[i] (N, nq) over `threads` threads (GIL released): one BandResult each.
    """

def newton_batch(arm: Arm, starts: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], targets: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], anchors: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)]], options: NewtonOptions, threads: int = 1) -> NewtonBatch:
    """
    newton_solve from each start (N, nq) to its target (N, target_size), anchored at each anchor array (N, nq).
    """

class ScoreLevel(enum.Enum):
    """How far entry_scores goes: Q0, ZERO_M (q0 and q_m) or BAND."""

    Q0 = 0

    ZERO_M = 1

    BAND = 2

class EntryScores:
    """Every score of N entries up to a level; None where not computed."""

    @property
    def at_q0(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, 5), order='C')]:
        """(N, 5) e1, e2, e3, e4, L_hat at q0; NaN rows for non-finite q"""

    @property
    def q_m(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')] | None:
        """(N, nq) by Newton to x(s_m) (or given); NaN rows where Newton fails"""

    @property
    def at_qm(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, 5), order='C')] | None:
        """(N, 5)"""

    @property
    def q_first(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')] | None:
        """(N, nq) the coarse band's node at s_1"""

    @property
    def q_second(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')] | None:
        """(N, nq) the coarse band's node at s_2"""

    @property
    def at_band(self) -> NDArray[numpy.float64] | None:
        """(2, N, 5) at q_first and at q_second"""

    @property
    def phase_seconds(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """(3,) q0 scores; q_m and its; band nodes and theirs [s]"""

def scores(arm: Arm, Q: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], directions: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], dweights: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], tangents: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], qweights: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], s_max: float, threads: int = 1) -> Annotated[NDArray[numpy.float64], dict(shape=(None, 5), order='C')]:
    """
    Scores (N, 5): e1, e2, e3, e4, L_hat at each configuration; NaN rows for non-finite q.
    """

def entry_scores(arm: Arm, Q0: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], directions: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], dweights: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], tangents: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], qweights: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], s_max: float, level: ScoreLevel, targets: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], options: NewtonOptions, q_m: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)] | None, threads: int = 1) -> EntryScores:
    """
    Every score of each entry Q0[i] up to `level`, in one pass over `threads` threads; q_m, if given, replaces the first Newton run.
    """

class SplineStatus(enum.Enum):
    """How a refinement ended: OK, NEWTON_FAILED or EXHAUSTED."""

    OK = 0

    NEWTON_FAILED = 1

    EXHAUSTED = 2

class SplineResult:
    """The periodic spline refinement of one Q-loop."""

    @property
    def status(self) -> SplineStatus: ...

    @property
    def s(self) -> NDArray[numpy.float64]:
        """(K,) nodes [m]"""

    @property
    def q(self) -> NDArray[numpy.float64]:
        """(K, nq) node configurations"""

    @property
    def p(self) -> NDArray[numpy.float64]:
        """(K, nv) joint coordinates (empty unless OK)"""

    @property
    def coefs(self) -> NDArray[numpy.float64]:
        """(4, K - 1, nv) of p - ramp, highest power first (empty unless OK)"""

    @property
    def max_error(self) -> float:
        """[m]"""

    @property
    def s_at_max(self) -> float:
        """[m]"""

    @property
    def inserted(self) -> int: ...

    @property
    def fail_s(self) -> float:
        """where a failed refinement stopped [m]"""

    @property
    def fail_value(self) -> float:
        """its Newton residual or tracking error [m]"""

    @property
    def rounds(self) -> int: ...

    @property
    def seconds(self) -> float:
        """wall time of this refinement [s]"""

    @property
    def limit_excess(self) -> float:
        """largest excess beyond the position limits [rad or m]"""

    @property
    def certified(self) -> int:
        """segment checks settled by the error bound"""

def smooth_loop_batch(arm: Arm, loop: Loop, s: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)]], q: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)]], tolerance: float, options: NewtonOptions, points: int = 16, max_inserted: int = 200, threads: int = 1) -> list[SplineResult]:
    """
    The periodic spline refinement of each Q-loop (s[i] (K,), q[i] (K, nq)): one SplineResult each.
    """

class LimitKind(enum.Enum):
    """A kind of limit on the timed profile."""

    VELOCITY = 0

    ACCELERATION = 1

    TORQUE = 2

class ToppStatus(enum.Enum):
    """How a TOPP-RA run ended."""

    OK = 0

    GRAVITY = 1

    INFEASIBLE = 2

    CHECK_CAP = 3

class ToppOptions:
    """Options of the native TOPP-RA (topp.hpp)."""

    def __init__(self) -> None: ...

    @property
    def continuous(self) -> bool: ...

    @continuous.setter
    def continuous(self, arg: bool, /) -> None: ...

    @property
    def seam_tolerance(self) -> float: ...

    @seam_tolerance.setter
    def seam_tolerance(self, arg: float, /) -> None: ...

    @property
    def check_points(self) -> int: ...

    @check_points.setter
    def check_points(self, arg: int, /) -> None: ...

    @property
    def margin(self) -> float: ...

    @margin.setter
    def margin(self, arg: float, /) -> None: ...

    @property
    def margin_check(self) -> float: ...

    @margin_check.setter
    def margin_check(self, arg: float, /) -> None: ...

    @property
    def max_tightenings(self) -> int: ...

    @max_tightenings.setter
    def max_tightenings(self, arg: int, /) -> None: ...

    @property
    def active_tolerance(self) -> float: ...

    @active_tolerance.setter
    def active_tolerance(self, arg: float, /) -> None: ...

class ToppActive:
    """A limit active on the profile, within active_tolerance of its bound."""

    @property
    def kind(self) -> LimitKind: ...

    @property
    def joint(self) -> int: ...

    @property
    def s_first(self) -> float:
        """first active gridpoint s [m]"""

    @property
    def s_last(self) -> float:
        """last active gridpoint s [m]"""

    @property
    def length(self) -> float:
        """the s measure where it is active [m]"""

class ToppResult:
    """The time-optimal profile of one path, or why there is none."""

    @property
    def status(self) -> ToppStatus: ...

    @property
    def grid(self) -> NDArray[numpy.float64]:
        """(M,) s [m]"""

    @property
    def sd(self) -> NDArray[numpy.float64]:
        """(M,) ds/dt [m/s]"""

    @property
    def duration(self) -> float:
        """[s]"""

    @property
    def seam_speed(self) -> float:
        """ds/dt at s = 0 [m/s]"""

    @property
    def tightenings(self) -> int: ...

    @property
    def backward_passes(self) -> int: ...

    @property
    def max_ratio(self) -> float:
        """largest value / limit on the check points"""

    @property
    def fail_kind(self) -> LimitKind | None: ...

    @property
    def fail_joint(self) -> int: ...

    @property
    def fail_s(self) -> float:
        """[m]"""

    @property
    def fail_value(self) -> float:
        """GRAVITY: |g_j| [N m]"""

    @property
    def active(self) -> list[ToppActive]:
        """active limits, the longest first"""

def topp_batch(arm: Arm | None, breaks: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)]], coefs: Sequence[Annotated[NDArray[numpy.float64], dict(order='C', device='cpu', writable=False)]], grids: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)]], v_max: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], a_max: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], tau: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)] | None, options: ToppOptions, threads: int = 1, grid_parts: Sequence[int] | None = None) -> list[ToppResult]:
    """
    TOPP-RA of each periodic cubic spline (breaks (K,), coefs (4, K-1, nv)) on its grid (or, given grid_parts, on every spline segment cut into that many equal parts): one ToppResult each.
    """
