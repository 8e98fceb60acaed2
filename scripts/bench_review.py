"""Benchmark of the run review on the 45 s, 100 Hz §7.4.1 bag (4500 ticks, two UVMS, four arms).

    python scripts/bench_review.py [--run DIR] [--repeat N] [--no-animation]

Run it in the suite's environment (``./uvms shell`` or ``source scripts/env.sh``).
The bag is produced once with the main job (``run_suite --scenario
ros2_ws/src/uvms_core/scenarios/7.4.1.yaml --no-review``) into ``--run`` (default
``runs/bench-review-7.4.1``) and reused afterwards. Each repetition runs the
installed ``review`` command on it, as a user would, into a fresh output
folder; the script prints every wall time (s) and their median, and compares
the median with the target of 30 s. The main job runs on a ROS domain of its
own (``run_suite --domain auto``), so other runs on the machine cannot talk
into its bag.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ament_index_python.packages import get_package_prefix

from uvms_mission.bag import bag_info

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios" / "7.4.1.yaml"
DEFAULT_RUN = REPO / "runs" / "bench-review-7.4.1"
TARGET = 30.0               # s: the median review time must stay under this
EXPECTED_TICKS = 4500       # 45 s at 100 Hz


def executable(name: str) -> str:
    """Path of an installed uvms_mission console script (``ros2 run uvms_mission <name>``)."""
    return str(Path(get_package_prefix("uvms_mission")) / "lib" / "uvms_mission" / name)


def produce_bag(run: Path) -> None:
    """Run the main job on §7.4.1 into ``run`` (bag only, no review)."""
    print(f"producing the bag: main job on {SCENARIO.name} into {run} ...", flush=True)
    result = subprocess.run([executable("run_suite"), "--scenario", str(SCENARIO), "--output", str(run),
                             "--no-review"], capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"bench_review: the main job failed (exit {result.returncode}):\n{result.stdout[-2000:]}"
                 f"{result.stderr[-2000:]}")


def main() -> int:
    """Produce the bag if needed, time the reviews, print the figures; 1 when the median misses the target."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--run", type=Path, default=DEFAULT_RUN, help=f"run folder of the bag (default {DEFAULT_RUN})")
    parser.add_argument("--repeat", type=int, default=5, help="reviews to time (default 5)")
    parser.add_argument("--no-animation", action="store_true", help="time the review without the GIF")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    if not (args.run / "bag").is_dir():
        produce_bag(args.run)
    info = bag_info(args.run / "bag")
    joint_states = next((t.message_count for t in info.topics if t.name == "/uvms/joint_states"), 0)
    if not info.complete or joint_states != EXPECTED_TICKS + 1:
        sys.exit(f"bench_review: {info.path} is not a complete 45 s, 100 Hz run ({joint_states} joint states, "
                 f"complete: {info.complete}); remove {args.run} to produce it again")
    size = info.path.stat().st_size / 1e6
    print(f"bag {info.path}: {sum(t.message_count for t in info.topics)} messages, {size:.1f} MB, "
          f"{(info.end_time - info.start_time) * 1e-9:.1f} s of sim time")
    command = [executable("review"), str(args.run)] + (["--no-animation"] if args.no_animation else [])
    times = []
    with tempfile.TemporaryDirectory(prefix="bench-review-") as scratch:
        for k in range(args.repeat):
            started = time.perf_counter()
            result = subprocess.run(command + ["--output", str(Path(scratch) / str(k))], capture_output=True, text=True)
            times.append(time.perf_counter() - started)
            if result.returncode != 0:
                sys.exit(f"bench_review: review failed: {result.stderr.strip()}")
            print(f"  review {k + 1}/{args.repeat}: {times[-1]:.2f} s", flush=True)
    median = statistics.median(times)
    print(f"review{' --no-animation' if args.no_animation else ''} of {args.run.name}: median {median:.2f} s "
          f"(min {min(times):.2f}, max {max(times):.2f}, {args.repeat} runs, whole command incl. start-up); "
          f"target < {TARGET:.0f} s: {'met' if median < TARGET else 'MISSED'}")
    return 0 if median < TARGET else 1


if __name__ == "__main__":
    sys.exit(main())
