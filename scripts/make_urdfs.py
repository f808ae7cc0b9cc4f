"""Generate the paper's pendulum URDFs (pend3, pend5, arm22).

Example:
    python scripts/make_urdfs.py --out rik_pin/data/urdf

"""

from __future__ import annotations

import argparse

from rik_pin.kinematics.paper_arms import write_paper_urdfs


def main(argv: list[str] | None = None) -> None:
    """Write the URDF files and print their paths."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--out", default="rik_pin/data/urdf", help="output folder (default: %(default)s)"
    )
    args = parser.parse_args(argv)
    for path in write_paper_urdfs(args.out):
        print(path)


if __name__ == "__main__":
    main()
