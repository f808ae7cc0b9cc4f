"""Jerk-limited timing against the jerk-free native TOPP-RA, on the same loops.

Cases: the main job's pend5 line (jerk limit 2000 rad/s³ on every joint), ur5 (xyz) a 10 cm
square at its start posture (1000 rad/s³), panda (pose) a 10 cm square in the tool frame
(Franka's datasheet jerk limits), in both cycle modes. Each case solves ``--entries``
sampled entries (seed 0), times every converged loop without jerk limits (the native
TOPP-RA), then times the same profiles under the jerk limits (``rik_pin.timing.jerk``), and
reports per case the median and largest T_jerk / T, the LP passes, the certification's
uniform slow-down, the largest jerk / limit of the 1 kHz samples by finite differences, and
the seconds per candidate of each timing (one core).

Example:
    python benchmarks/bench_jerk.py --entries 10
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from machine import machine  # noqa: E402

import rik_pin as rk  # noqa: E402
from rik_pin._io import write_json_atomic  # noqa: E402
from rik_pin.timing.jerk import jerk_limited  # noqa: E402
from rik_pin.timing.limits import JERK_DEFAULTS  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CASES = {
    "pend5": (None, 2000.0),
    "ur5": (rk.LoopSpec("rectangle", "tool", width=0.1, height=0.1), 1000.0),
    "panda": (rk.LoopSpec("rectangle", "tool", width=0.1, height=0.1), None),
}


def _fd_jerk(trajectory: rk.TimedTrajectory, jerk: np.ndarray) -> float:
    q = trajectory.q
    if trajectory.mode is rk.CycleMode.CONTINUOUS:
        q = np.vstack([q[:-1], q])
    else:
        q = np.vstack([np.repeat(q[:1], 3, 0), q, np.repeat(q[-1:], 3, 0)])
    dt = float(trajectory.t[1] - trajectory.t[0])
    return float(np.max(np.abs(np.diff(q, 3, 0) / dt**3) / jerk))


def run_case(robot: str, mode: str, entries: int) -> dict[str, object]:
    loop, value = CASES[robot]
    spec = {"loop": loop} if loop is not None else {}
    job = rk.SolveJob(
        arm=rk.ArmSpec(robot=robot), entries=rk.SampledEntries(entries, seed=0),
        timing=rk.TimingOptions(mode=mode), **spec,
    )  # fmt: skip
    start = time.perf_counter()
    result = rk.run_job(job)
    cycles = [c for c in result.cycles if c is not None]
    jerk = (
        np.array(list(JERK_DEFAULTS["panda"].values()))
        if value is None
        else np.full(len(cycles[0].timed.limits.velocity), value)
    )
    ratios, passes, stretches, fd, seconds, failed = [], [], [], [], [], 0
    for cycle in cycles:
        begin = time.process_time()
        try:
            found = jerk_limited(cycle.timed, jerk)
        except rk.RikError:
            failed += 1
            continue
        seconds.append(time.process_time() - begin)
        timed = replace(cycle.timed, law=found.law, duration=found.duration)
        ratios.append(timed.duration / cycle.duration)
        stretches.append(found.stretch)
        passes.append(found.passes)
        limited = rk.TimedLoop(cycle.smooth, timed, 0.0, 0.0, None, None)
        fd.append(_fd_jerk(limited.sample(rate=1000.0), jerk))
    free = [c.timing_seconds for c in cycles]
    row = {
        "robot": robot, "mode": mode, "jerk_limit": jerk.tolist(), "timed": len(cycles),
        "failed": failed, "ratio_median": float(np.median(ratios)), "ratio_max": max(ratios),
        "ratio_min": min(ratios), "stretch_max": max(stretches), "fd_jerk_max": max(fd),
        "lp_passes_median": float(np.median(passes)), "lp_passes_max": max(passes),
        "jerk_ms_median": 1e3 * float(np.median(seconds)),
        "topp_ms_median": 1e3 * float(np.median(free)),
        "total_s": time.perf_counter() - start,
    }  # fmt: skip
    print(
        f"{robot:6s} {mode:10s} timed {len(cycles):3d}  T_jerk/T median {row['ratio_median']:.3f}"
        f" [{row['ratio_min']:.3f}, {row['ratio_max']:.3f}]  stretch <= {row['stretch_max']:.3f}"
        f"  FD jerk <= {row['fd_jerk_max']:.3f}  LP passes {row['lp_passes_median']:.0f}"
        f" (<= {row['lp_passes_max']})  jerk {row['jerk_ms_median']:.0f} ms"
        f"  TOPP-RA {row['topp_ms_median']:.2f} ms per candidate"
    )
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--entries", type=int, default=10)
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "jerk.json")
    args = parser.parse_args()
    rows = [run_case(r, m, args.entries) for r in CASES for m in ("continuous", "stop")]
    write_json_atomic(args.out, {"machine": machine(), "entries": args.entries, "cases": rows})
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
