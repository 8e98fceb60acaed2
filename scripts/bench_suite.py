#!/usr/bin/env python3
"""Benchmark of the main job in lockstep: wall time and real-time factor per executor and process layout.

Runs ``run_suite`` on a scenario (default §7.1.1, 3200 ticks) ``--repeat`` times
per executor and layout (``separate``: one process per node, the main job's
default; ``composed``: mission, guidance and sim in one process,
``run_suite --compose``), the runs of all rows interleaved so that a busy
spell of the shared machine does not fall on one row only, and prints the
median stepping wall time, the real-time factor (simulated time / stepping
wall time) and the DDS tick round trip (stepping wall time / ticks: sim →
mission → guidance → sim, every node's callbacks included), with each row's
real-time factor as a ratio to the first row's. A row whose runs all fail or
exceed ``--timeout`` is reported as such. With ``--baseline DIR`` (another
checkout of the repo, set up with ``./uvms setup``, e.g. the previous commit)
every row is run from that checkout too, in its own environment and
interleaved with this one's, and the ratio column compares each row with its
baseline twin. ``--views on off`` runs every row with the scene view (the main
job's default) and without it (``run_suite --no-view``): the observer's cost
in the same run. Run it in the suite's environment:

    ./uvms shell
    python scripts/bench_suite.py --repeat 3
    python scripts/bench_suite.py --repeat 5 --layouts composed --executors events --baseline /tmp/previous
    python scripts/bench_suite.py --repeat 5 --executors events --views on off
"""

from __future__ import annotations

import argparse
import json
import shlex
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios"


def run_suite_of(checkout: Path) -> Path:
    """The installed main job of a checkout."""
    return checkout / "ros2_ws" / "install" / "uvms_bringup" / "lib" / "uvms_bringup" / "run_suite"


def one_run(checkout: Path, scenario: Path, executor: str, layout: str, view: str, timeout: float) -> dict | str:
    """The summary of one run of ``checkout``'s main job (in that checkout's environment), or why it failed."""
    with tempfile.TemporaryDirectory() as folder:
        command = [str(run_suite_of(checkout)), "--scenario", str(scenario), "--output", folder, "--executor", executor,
                   "--timeout", str(timeout), "--no-review", *(["--compose"] if layout == "composed" else []),
                   *(["--no-view"] if view == "off" else [])]
        if checkout != REPO:  # its own venv, install and ament index, not this checkout's
            command = ["bash", "-c", f"source {shlex.quote(str(checkout / 'scripts' / 'env.sh'))} && exec "
                       + shlex.join(command)]
        try:
            result = subprocess.run(command, capture_output=True, text=True, timeout=timeout + 30)
        except subprocess.TimeoutExpired:
            return f"no end within {timeout + 30:g} s"
        summary_file = Path(folder) / "summary.json"
        if result.returncode != 0 or not summary_file.is_file():
            if result.stdout.count("\n") > 1:
                return result.stdout.strip().splitlines()[1]
            return f"exit {result.returncode}"
        return json.loads(summary_file.read_text())


def main() -> int:
    """Print one line per checkout, executor and layout: median wall time, real-time factor, tick round trip, ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=SCENARIOS / "7.1.1.yaml")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--executors", nargs="+", default=["single_threaded", "events"])
    parser.add_argument("--layouts", nargs="+", choices=("separate", "composed"), default=["separate", "composed"])
    parser.add_argument("--views", nargs="+", choices=("on", "off"), default=["on"],
                        help="with the scene view, without it (--no-view), or both")
    parser.add_argument("--timeout", type=float, default=90.0, help="wall-time limit of one run (s)")
    parser.add_argument("--baseline", type=Path, help="another checkout, set up, whose rows each row is compared with")
    args = parser.parse_args()
    checkouts = [REPO]
    if args.baseline is not None:
        baseline = args.baseline.resolve()
        if not run_suite_of(baseline).is_file():
            parser.error(f"--baseline {baseline}: no {run_suite_of(baseline)} (run ./uvms setup there)")
        checkouts = [baseline, REPO]
    rows = [(checkout, executor, layout, view) for layout in args.layouts for executor in args.executors
            for view in args.views for checkout in checkouts]
    results: dict[tuple[Path, str, str, str], list[dict | str]] = {row: [] for row in rows}
    for _ in range(args.repeat):
        for row in rows:
            checkout, executor, layout, view = row
            results[row].append(one_run(checkout, args.scenario, executor, layout, view, args.timeout))
    label = {checkout: "baseline" if checkout != REPO else "this" for checkout in checkouts}
    print(f"{'checkout':9} {'executor':16} {'layout':9} {'view':4} {'runs':>4} {'wall (s)':>9} {'RTF':>6} "
          f"{'round trip (ms)':>16} {'RTF ratio':>9}")
    first_rtf, twin_rtf = None, {}
    for row in rows:
        checkout, executor, layout, view = row
        good = [r for r in results[row] if isinstance(r, dict)]
        head = f"{label[checkout]:9} {executor:16} {layout:9} {view:4}"
        if not good:
            print(f"{head} {0:>4}  failed: {results[row][0]}")
            continue
        wall = statistics.median(r["wall_time"] for r in good)
        rtf = statistics.median(r["real_time_factor"] for r in good)
        trip = 1e3 * statistics.median(r["wall_time"] / r["ticks"] for r in good)
        first_rtf = first_rtf or rtf
        if checkout != REPO:
            twin_rtf[executor, layout, view] = rtf
        # With a baseline, a row whose twin failed has no ratio (not one against an unrelated row).
        reference = twin_rtf.get((executor, layout, view)) if args.baseline is not None else first_rtf
        ratio = f"{rtf / reference:9.2f}" if reference else f"{'–':>9}"
        print(f"{head} {len(good):>4} {wall:9.3f} {rtf:6.2f} {trip:16.3f} {ratio}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
