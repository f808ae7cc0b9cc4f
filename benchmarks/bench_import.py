"""Time ``import rik_pin`` in fresh interpreters and list the heavy modules it pulls in.

Each run starts a new ``python`` (this interpreter's executable, with ``-X importtime``
off), times ``import rik_pin`` with ``time.perf_counter`` inside it, and reports which of
the heavy optional modules (toppra, coal, matplotlib, meshcat, scipy.optimize,
scipy.interpolate, yaml, tqdm) are in ``sys.modules`` afterwards. The same is measured for
``import pinocchio`` alone, the floor rik_pin cannot go below (``pinocchio`` itself loads
coal's bindings, so ``coal`` after ``import rik_pin`` is not rik_pin's doing when it is
there after ``import pinocchio`` too). Prints the best and median wall times and writes
``benchmarks/results/import.json``.

Example:
    python benchmarks/bench_import.py --runs 5

"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any

from machine import machine

ROOT = Path(__file__).resolve().parent.parent

#: Modules rik_pin imports only where they are used, never with the package.
HEAVY = (
    "toppra",
    "coal",
    "matplotlib",
    "meshcat",
    "scipy.optimize",
    "scipy.interpolate",
    "yaml",
    "tqdm",
)

_PROBE = """
import json, sys, time
start = time.perf_counter()
import {module}
seconds = time.perf_counter() - start
print(json.dumps({{"seconds": seconds, "loaded": [m for m in {heavy!r} if m in sys.modules]}}))
"""


def probe(module: str) -> tuple[float, list[str]]:
    """Wall time [s] of ``import module`` in a fresh interpreter, and the heavy modules loaded.

    Raises:
        subprocess.CalledProcessError: the import failed in the child.
    """
    code = _PROBE.format(module=module, heavy=HEAVY)
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    record = json.loads(out.stdout.strip().splitlines()[-1])
    return float(record["seconds"]), list(record["loaded"])


def measure(module: str, runs: int) -> dict[str, Any]:
    """Best and median of ``runs`` fresh imports of ``module``, and what the last one loaded."""
    times: list[float] = []
    loaded: list[str] = []
    for _ in range(runs):
        seconds, loaded = probe(module)
        times.append(seconds)
    return {
        "runs": runs,
        "best_s": min(times),
        "median_s": statistics.median(times),
        "times_s": times,
        "heavy_loaded": loaded,
    }


def main(argv: list[str] | None = None) -> None:
    """Measure ``import rik_pin`` and ``import pinocchio``, print them and write the JSON."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--runs", type=int, default=5, help="fresh interpreters per module")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "import.json")
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error(f"--runs must be >= 1, got {args.runs}")
    cases = {module: measure(module, args.runs) for module in ("rik_pin", "pinocchio")}
    own = sorted(set(cases["rik_pin"]["heavy_loaded"]) - set(cases["pinocchio"]["heavy_loaded"]))
    print(f"{'import':<10} {'best s':>7} {'median s':>9}  heavy modules loaded")
    for module, row in cases.items():
        loaded = ", ".join(row["heavy_loaded"]) or "-"
        print(f"{module:<10} {row['best_s']:>7.3f} {row['median_s']:>9.3f}  {loaded}")
    print(f"loaded by rik_pin beyond pinocchio: {', '.join(own) or 'none'}")

    from rik_pin._io import write_json_atomic  # after the measurements: the parent's import

    write_json_atomic(
        args.out,
        {
            "benchmark": "bench_import",
            "heavy_modules": list(HEAVY),
            "machine": machine(),
            "cases": cases,
            "heavy_loaded_by_rik_pin": own,
        },
    )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
