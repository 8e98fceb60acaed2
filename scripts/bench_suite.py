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
exceed ``--timeout`` is reported as such. Run it in the suite's environment:

    ./uvms shell
    python scripts/bench_suite.py --repeat 3
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RUN_SUITE = REPO / "ros2_ws" / "install" / "uvms_mission" / "lib" / "uvms_mission" / "run_suite"


def one_run(scenario: Path, executor: str, layout: str, timeout: float) -> dict | str:
    """The summary of one run, or why it failed."""
    with tempfile.TemporaryDirectory() as folder:
        command = [str(RUN_SUITE), "--scenario", str(scenario), "--output", folder, "--executor", executor,
                   "--timeout", str(timeout), "--no-review", *(["--compose"] if layout == "composed" else [])]
        try:
            result = subprocess.run(command, capture_output=True, text=True, timeout=timeout + 30)
        except subprocess.TimeoutExpired:
            return f"no end within {timeout + 30:g} s"
        summary_file = Path(folder) / "summary.json"
        if result.returncode != 0 or not summary_file.is_file():
            return result.stdout.strip().splitlines()[1] if result.stdout.count("\n") > 1 else f"exit {result.returncode}"
        return json.loads(summary_file.read_text())


def main() -> int:
    """Print one line per executor and layout: median wall time, real-time factor, tick round trip, ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=REPO / "config" / "scenarios" / "7.1.1.yaml")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--executors", nargs="+", default=["single_threaded", "events"])
    parser.add_argument("--layouts", nargs="+", choices=("separate", "composed"), default=["separate", "composed"])
    parser.add_argument("--timeout", type=float, default=90.0, help="wall-time limit of one run (s)")
    args = parser.parse_args()
    rows = [(executor, layout) for layout in args.layouts for executor in args.executors]
    results: dict[tuple[str, str], list[dict | str]] = {row: [] for row in rows}
    for _ in range(args.repeat):
        for executor, layout in rows:
            results[executor, layout].append(one_run(args.scenario, executor, layout, args.timeout))
    print(f"{'executor':16} {'layout':9} {'runs':>4} {'wall (s)':>9} {'RTF':>6} {'round trip (ms)':>16} {'RTF ratio':>9}")
    baseline = None
    for executor, layout in rows:
        good = [r for r in results[executor, layout] if isinstance(r, dict)]
        if not good:
            print(f"{executor:16} {layout:9} {0:>4}  failed: {results[executor, layout][0]}")
            continue
        wall = statistics.median(r["wall_time"] for r in good)
        rtf = statistics.median(r["real_time_factor"] for r in good)
        trip = 1e3 * statistics.median(r["wall_time"] / r["ticks"] for r in good)
        baseline = baseline or rtf
        print(f"{executor:16} {layout:9} {len(good):>4} {wall:9.3f} {rtf:6.2f} {trip:16.3f} {rtf / baseline:9.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
