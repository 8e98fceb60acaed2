"""``review``: plots, scene pictures, animation, KPIs and an HTML report of a recorded run.

    review BAG_OR_RUN_DIR [--scenario FILE] [--output DIR] [--no-animation]
    review --compare A B [--scenario FILE] [--output DIR]

The first form writes into ``<run>/review`` (or ``--output``) and prints the
KPI table and any warning about the bag (cut short, damaged, two publishers on
a stream); the second writes ``compare.json``, ``compare.png`` and
``compare.html`` into ``--output`` (default ``./review-compare``) and prints
the KPI differences (B − A). Errors are one line on stderr, exit status 1.
See docs/review.md for every KPI.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from uvms_mission.review import ReviewError, compare, format_differences, kpi_table, review

DEFAULT_COMPARE_OUTPUT = Path("review-compare")


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(prog="review", description=__doc__.split("\n", 1)[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("bag", nargs="?", type=Path, help="run folder (holding bag/), bag folder or .mcap file")
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("A", "B"), help="compare the KPIs of two bags")
    parser.add_argument("--scenario", type=Path, help="scenario file (default: the one the active chain names)")
    parser.add_argument("--output", type=Path, help="output folder (default <run>/review, or ./review-compare)")
    parser.add_argument("--no-animation", action="store_true", help="skip the GIF (faster)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``review`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if (args.bag is None) == (args.compare is None):
        parser.error("give either one bag or --compare A B")
    started = time.perf_counter()
    try:
        if args.compare is not None:
            output, differences = compare(*args.compare, output=args.output or DEFAULT_COMPARE_OUTPUT,
                                          scenario=args.scenario)
            print(format_differences(differences))
            print(f"comparison written to {output / 'compare.html'} ({time.perf_counter() - started:.1f} s)")
        else:
            result = review(args.bag, args.output, args.scenario, animation=not args.no_animation)
            print(kpi_table(result.kpis))
            for warning in result.warnings:
                print(f"warning: {warning}")
            print(f"review written to {result.report} ({time.perf_counter() - started:.1f} s)")
    except ReviewError as error:
        print(f"review: error: {error}", file=sys.stderr)
        return 1
    except OSError as error:   # writing the output (disk full, permissions)
        print(f"review: error: {error.filename or ''}: {error.strerror}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
