"""What a user waits for: the main job end to end, and the results file at scale.

Each case runs ``rik-pin solve`` in a fresh process under ``/usr/bin/time -v`` and records
its wall time and peak memory (maximum resident set size); the variants of one comparison
run interleaved, ``--repeats`` times each, and the best is kept, so the ratios compare like
with like on a noisy machine:

- ``main``: the README's main job (pend5, 100 entries, timed) against ``--no-timing``;
- ``out``: ``--samples N --no-timing`` (default N = 100 000) without and with ``--out r.npz``:
  the cost of writing every candidate (the issue's bar: at most 1.5 times, in wall time and
  in peak memory).

Example:
    python benchmarks/bench_job.py --samples 100000 --repeats 1
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from machine import machine

ROOT = Path(__file__).resolve().parents[1]


def measure(argv: list[str]) -> dict[str, float]:
    """Wall time [s] and peak memory [MB] of one ``rik-pin`` run in a fresh process."""
    command = ["/usr/bin/time", "-v", sys.executable, "-m", "rik_pin", *argv]
    out = subprocess.run(command, capture_output=True, text=True, cwd=ROOT, check=False)
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({out.returncode}):\n{out.stderr[-2000:]}")
    wall = re.search(r"Elapsed \(wall clock\) time.*: (?:(\d+):)?(\d+):([\d.]+)", out.stderr)
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", out.stderr)
    assert wall is not None and rss is not None, out.stderr[-2000:]
    hours, minutes, seconds = (float(g) if g else 0.0 for g in wall.groups())
    return {"wall_s": 3600 * hours + 60 * minutes + seconds, "peak_mb": int(rss.group(1)) / 1024}


def compare(variants: dict[str, list[str]], repeats: int) -> dict[str, dict[str, float]]:
    """The best wall time and peak memory of each variant, run interleaved."""
    best: dict[str, dict[str, float]] = {}
    for _ in range(repeats):
        for name, argv in variants.items():
            got = measure(argv)
            old = best.get(name)
            best[name] = got if old is None else {k: min(old[k], got[k]) for k in got}
            print(f"  {name:<12} {got['wall_s']:8.2f} s {got['peak_mb']:9.1f} MB", flush=True)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100_000, help="entries of the out case")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each variant")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "job.json")
    args = parser.parse_args()
    results: dict[str, object] = {"machine": machine()}
    main_job = ["solve", "--urdf", "urdf/pend5.urdf", "--quiet"]
    print("main job (pend5, 100 entries):")
    main = compare({"timed": main_job, "no_timing": [*main_job, "--no-timing"]}, args.repeats)
    main["ratio_timed_over_untimed"] = {
        "wall": main["timed"]["wall_s"] / main["no_timing"]["wall_s"],
        "peak": main["timed"]["peak_mb"] / main["no_timing"]["peak_mb"],
    }
    results["main"] = main
    with tempfile.TemporaryDirectory() as folder:
        big = [*main_job, "--samples", str(args.samples), "--no-timing", "--show", "3"]
        print(f"{args.samples} entries, --no-timing, without and with --out:")
        out = compare(
            {"no_out": big, "out": [*big, "--out", str(Path(folder) / "r.npz")]}, args.repeats
        )
        out["file_mb"] = (Path(folder) / "r.npz").stat().st_size / 2**20
    out["ratio_out_over_no_out"] = {
        "wall": out["out"]["wall_s"] / out["no_out"]["wall_s"],
        "peak": out["out"]["peak_mb"] / out["no_out"]["peak_mb"],
    }
    results["out"] = {"samples": args.samples, **out}
    print(json.dumps({k: v for k, v in results.items() if k != "machine"}, indent=1))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
