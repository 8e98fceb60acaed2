#!/usr/bin/env python3
"""Benchmark of the main job in lockstep: wall time and real-time factor per executor.

Runs ``run_suite`` on a scenario (default §7.1.1, 3200 ticks) ``--repeat`` times
per executor and prints the median stepping wall time, the real-time factor
(simulated time / stepping wall time) and the DDS tick round trip (stepping
wall time / ticks: sim → mission → guidance → sim, every node's callbacks
included). An executor whose run fails or exceeds ``--timeout`` is reported
as such. Run it in the suite's environment:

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


def one_run(scenario: Path, executor: str, timeout: float) -> dict | str:
    """The summary of one run, or why it failed."""
    with tempfile.TemporaryDirectory() as folder:
        command = [str(RUN_SUITE), "--scenario", str(scenario), "--output", folder, "--executor", executor,
                   "--timeout", str(timeout)]
        try:
            result = subprocess.run(command, capture_output=True, text=True, timeout=timeout + 30)
        except subprocess.TimeoutExpired:
            return f"no end within {timeout + 30:g} s"
        summary_file = Path(folder) / "summary.json"
        if result.returncode != 0 or not summary_file.is_file():
            return result.stdout.strip().splitlines()[1] if result.stdout.count("\n") > 1 else f"exit {result.returncode}"
        return json.loads(summary_file.read_text())


def main() -> int:
    """Print one line per executor: median wall time, real-time factor, tick round trip."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=REPO / "config" / "scenarios" / "7.1.1.yaml")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--executors", nargs="+", default=["single_threaded", "events"])
    parser.add_argument("--timeout", type=float, default=90.0, help="wall-time limit of one run (s)")
    args = parser.parse_args()
    print(f"{'executor':16} {'runs':>4} {'wall (s)':>9} {'RTF':>6} {'round trip (ms)':>16}")
    for executor in args.executors:
        results = [one_run(args.scenario, executor, args.timeout) for _ in range(args.repeat)]
        good = [r for r in results if isinstance(r, dict)]
        if not good:
            print(f"{executor:16} {0:>4}  failed: {results[0]}")
            continue
        wall = statistics.median(r["wall_time"] for r in good)
        rtf = statistics.median(r["real_time_factor"] for r in good)
        trip = 1e3 * statistics.median(r["wall_time"] / r["ticks"] for r in good)
        print(f"{executor:16} {len(good):>4} {wall:9.3f} {rtf:6.2f} {trip:16.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
