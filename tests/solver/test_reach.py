"""The whole-loop reach check: reachable loops pass, loops partly out of reach name their s
ranges, halving a tool-frame loop makes it reachable, and ``rik-pin solve`` refuses a given
loop out of reach unless --allow-unreachable."""

import numpy as np
import pytest

import rik_pin as rk
from rik_pin.cli.solve import main
from rik_pin.errors import InvalidOptionError, UnreachableLoopError, UnreachableTargetError
from rik_pin.job import default_loop_checked
from rik_pin.loops import LoopFrame, LoopKind, LoopSpec
from rik_pin.solver import REACH_TOLERANCE, check_loop_reach, shrink_until_reachable
from rik_pin.solver.reach import reach_samples


@pytest.fixture(scope="module")
def xarm7():
    return rk.load_robot("xarm7")


@pytest.fixture(scope="module")
def xarm7_middle(xarm7):
    """The middle of xarm7's joint limits: its 10 cm tool square is out of reach there."""
    return 0.5 * (xarm7.limits.lower + xarm7.limits.upper)


def square(arm, q, side):
    return rk.tool_loop(arm, "rectangle", q, width=side, height=side)


def timed(name, report):
    print(f"{name}: {report.seconds * 1000:.1f} ms, {report.message()}")
    return report


# --- reachable loops ------------------------------------------------------------------------


def test_pend5_main_job_line_is_reachable(pend5):
    report = timed("pend5 line", check_loop_reach(pend5, rk.line([3.5, 0.1], [0.0, 1.0])))
    assert report.reachable and report.unreachable_ranges == ()
    assert report.tolerance == REACH_TOLERANCE == 1e-4
    assert np.all(report.residual < 1e-9)
    assert "within reach" in report.message()
    assert report.seconds < 0.5


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_10cm_tool_square_is_reachable(name, request):
    arm = request.getfixturevalue(name)
    q = rk.start_posture(arm)
    report = timed(f"{name} 10 cm square", check_loop_reach(arm, square(arm, q, 0.1), q_start=q))
    assert report.reachable
    assert report.seconds < 0.5
    # every configuration of the report puts the tool on its sample
    loop = square(arm, q, 0.1)
    errors = arm.tracking_errors(report.configurations, loop.point(report.s))
    np.testing.assert_allclose(errors, report.residual, atol=1e-12)
    assert arm.limits.contains(report.configurations[0])


def test_continuous_joints_are_checked_on_the_tangent(kinova):
    assert not kinova.is_vector_space
    q = rk.start_posture(kinova)
    near = check_loop_reach(kinova, square(kinova, q, 0.1), q_start=q)
    assert timed("kinova 10 cm square", near).reachable
    far = rk.tool_loop(kinova, "line", q, delta=[1.5, 0.0, 0.0])
    report = timed("kinova 1.5 m line", check_loop_reach(kinova, far, samples=8, q_start=q))
    assert not report.reachable and report.worst > 0.1


def test_samples_are_even_and_include_the_farthest_point():
    loop = rk.line([0.0, 0.0], [0.0, 1.0])
    s = reach_samples(loop, 5)
    np.testing.assert_allclose(s, [0.0, 0.4, 0.8, 1.0, 1.2, 1.6])
    assert loop.farthest_s == pytest.approx(1.0, abs=1e-3)


# --- loops partly out of reach -------------------------------------------------------------


def test_a_line_past_the_reach_names_its_far_part(pend3):
    # |(2, 2.7)| = 3.36 m from the base, the arm reaches 3 m: the far end misses by 0.36 m
    loop = rk.line([2.0, 0.1], [0.0, 2.6])
    with pytest.raises(UnreachableTargetError):  # the crude sum-of-links bound sees it too
        rk.solver.Problem(pend3, loop)
    report = timed("pend3 long line", check_loop_reach(pend3, loop))
    assert not report.reachable
    [(s_from, s_to, worst)] = report.unreachable_ranges
    assert 2.0 < s_from < 2.6 < s_to < 3.2
    assert worst == pytest.approx(np.hypot(2.0, 2.7) - 3.0, abs=1e-4)


def test_xarm7_square_is_out_of_reach_on_its_far_side(xarm7, xarm7_middle):
    q = xarm7_middle
    report = timed("xarm7 10 cm square", check_loop_reach(xarm7, square(xarm7, q, 0.1), q_start=q))
    assert not report.reachable
    [(s_from, s_to, worst)] = report.unreachable_ranges
    assert 0.08 < s_from <= 0.1 + 1e-9 and 0.2 <= s_to < 0.25
    assert 0.01 < worst < 0.025
    message = report.message()
    assert message.startswith("the loop is out of reach for s in [0.1, 0.2")
    assert " cm)" in message
    assert report.seconds < 1.0  # about 0.3 s: the restarts of the unreached samples
    half = check_loop_reach(xarm7, square(xarm7, q, 0.05), q_start=q)
    assert timed("xarm7 5 cm square", half).reachable


def test_same_generator_seed_same_report(xarm7, xarm7_middle):
    loop = square(xarm7, xarm7_middle, 0.1)
    a = check_loop_reach(xarm7, loop, q_start=xarm7_middle, rng=np.random.default_rng(5))
    b = check_loop_reach(xarm7, loop, q_start=xarm7_middle, rng=np.random.default_rng(5))
    assert a == b  # the timing is not compared


def test_shrink_until_reachable_halves_the_square(xarm7, xarm7_middle):
    spec = LoopSpec(LoopKind.RECTANGLE, LoopFrame.TOOL, width=0.1, height=0.1)
    loop, shrunk, report, halvings = shrink_until_reachable(xarm7, spec, xarm7_middle)
    assert halvings == 1 and report.reachable
    assert shrunk.width == pytest.approx(0.05) and shrunk.height == pytest.approx(0.05)
    assert loop.s_max == pytest.approx(0.2)
    np.testing.assert_allclose(loop.start, xarm7.fk(xarm7_middle), atol=1e-12)
    # no halving allowed: the square comes back as it is, with its failing report
    _, same, failing, none = shrink_until_reachable(xarm7, spec, xarm7_middle, max_halvings=0)
    assert none == 0 and same == spec and not failing.reachable


def test_default_loop_is_shrunk_only_when_out_of_reach(xarm7, xarm7_middle, ur5):
    loop, report, halvings = default_loop_checked(xarm7, xarm7_middle)
    assert halvings == 1 and report.reachable and loop.s_max == pytest.approx(0.2)
    loop, report, halvings = default_loop_checked(ur5)
    assert halvings == 0 and report.reachable and loop.s_max == pytest.approx(0.4)


def test_bad_options_are_refused(pend5):
    loop = rk.line([3.5, 0.1], [0.0, 1.0])
    for options in ({"samples": 0}, {"restarts": -1}, {"tolerance": 0.0}):
        with pytest.raises(InvalidOptionError):
            check_loop_reach(pend5, loop, **options)


# --- the command line -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def q_middle_args(xarm7_middle):
    return ["--robot", "xarm7", "--q-start", *(f"{v:.9f}" for v in xarm7_middle)]


def test_cli_refuses_a_given_loop_out_of_reach(q_middle_args, capsys):
    argv = [*q_middle_args, "--relative", "--width", "0.1", "--height", "0.1", "--quiet"]
    assert main([*argv, "--samples", "2"]) == 2
    err = capsys.readouterr().err
    assert "error: the loop is out of reach for s in [0.1, 0.2" in err
    assert "--allow-unreachable" in err and "Traceback" not in err
    assert issubclass(UnreachableLoopError, UnreachableTargetError)


def test_cli_solves_it_with_allow_unreachable(q_middle_args, capsys):
    argv = [*q_middle_args, "--relative", "--width", "0.1", "--height", "0.1", "--quiet"]
    # solved anyway; it does not converge, and a run where no loop converges exits with 1
    assert main([*argv, "--samples", "1", "--max-nodes", "20", "--allow-unreachable"]) == 1
    out, err = capsys.readouterr()
    assert (
        "note: the loop is out of reach" in out and "solving it anyway (--allow-unreachable)" in out
    )
    assert "warning:" not in err
    assert "none of the 1 loops converged" in err
    assert "reach check: out of reach at" in out and " s\n" in out


def test_cli_shrinks_the_default_square_and_says_so(q_middle_args, capsys):
    assert main([*q_middle_args, "--samples", "1", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "shrunk to a 5 cm square (1 halving)" in out
    assert "reach check: within reach at" in out
    assert "s_max = 0.2 m" in out


def test_cli_prints_the_reach_check_time_of_a_reachable_loop(capsys):
    assert main(["--robot", "pend5", "--samples", "2", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "reach check: within reach at 32 samples" in out and "shrunk" not in out
