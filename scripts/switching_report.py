#!/usr/bin/env python3
"""What the hybrid scenarios do at their switches, read from the recorded bags.

Runs the main job (lockstep over DDS, no review) on each hybrid scenario with
each switching mode and prints, from the bag alone, one row per run:

* the operating-state changes published on ``/uvms/operating_state``;
* the intervals during which each system's vehicle moves (recorded
  ``/uvms/joint_states``, speed above 1e-6 per s), over the vehicle joints
  some state makes secondary (§7.1.2b's yaw is turned by the task in every
  state and is left out);
* the smallest value of each protected variable (``events[].protect``, e.g.
  q_m2 > 0) over the recorded joints;
* the largest per-tick velocity change of any joint (a jump at a switch) and
  the largest task error of ``/uvms/guidance_status``.

Run it in the suite's environment (about 30 s per run):

    ./uvms shell
    python scripts/switching_report.py
    python scripts/switching_report.py --scenarios 7.1.2b-hybrid --switching smooth
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from uvms_core.protected import protected_values
from uvms_core.scenario import Scenario, load_scenario
from uvms_mission.bag import decode_messages
from uvms_mission.switching_metrics import largest_velocity_change, moving_intervals

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios"
RUN_SUITE = REPO / "ros2_ws" / "install" / "uvms_bringup" / "lib" / "uvms_bringup" / "run_suite"
HYBRID = ["7.1.2b-hybrid", "7.1.4", "7.3.2", "7.1.3", "7.1.1-obstacle", "7.3.1-join", "3d-two-uvms",
          "3d-panda-limits"]


def switched_vehicle_joints(scenario: Scenario, system: str) -> list[str]:
    """The vehicle joints of ``system`` that are secondary in at least one of its states."""
    spec = scenario.spec
    vehicle = next(c for c in scenario.chains if c.name == spec.systems[system].vehicle)
    states = spec.systems[system].states.values()
    return [v for v in vehicle.spec.variables if v not in spec.primary and any(v not in s.primary for s in states)]


def stamp_ns(decoded) -> int:
    """A message's header stamp (ns)."""
    return decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec


def report(scenario_file: Path, switching: str, timeout: float) -> str:
    """One markdown row for a run of ``scenario_file`` with ``switching``."""
    scenario = load_scenario(scenario_file)
    with tempfile.TemporaryDirectory() as folder:
        result = subprocess.run([str(RUN_SUITE), "--scenario", str(scenario_file), "--output", folder,
                                 "--switching", switching, "--no-review", "--timeout", str(timeout)],
                                capture_output=True, text=True, timeout=timeout + 60)
        if result.returncode != 0:
            return f"| {scenario_file.stem} | {switching} | main job exit {result.returncode} | | | | |"
        joints: dict[int, dict[str, float]] = {}
        changes, task_error = [], 0.0
        for message, decoded in decode_messages(Path(folder) / "bag"):
            if message.topic == "/uvms/joint_states":
                joints[stamp_ns(decoded)] = dict(zip(decoded.name, decoded.position))
            elif message.topic == "/uvms/operating_state" and stamp_ns(decoded) > 0:
                changes.append(f"{stamp_ns(decoded) * 1e-9:.2f}: " + ", ".join(f"{s.system} {s.state_name}"
                                                                               for s in decoded.systems))
            elif message.topic == "/uvms/guidance_status":
                task_error = max(task_error, decoded.task_error)
    stamps = sorted(joints)
    t = np.array(stamps) * 1e-9
    names = list(joints[stamps[0]])
    q = np.array([[joints[s][n] for n in names] for s in stamps])
    motion = []
    for system in scenario.spec.systems:
        columns = [names.index(v) for v in switched_vehicle_joints(scenario, system)]
        if columns:
            intervals = moving_intervals(t, q[:, columns])
            motion.append(f"{system} " + (", ".join(f"{a:.2f}–{b:.2f}" for a, b in intervals) or "still"))
    protected = [f"{p.signal} ≥ {q[:, names.index(p.signal)].min():.4f}" if p.safe_above else
                 f"{p.signal} ≤ {q[:, names.index(p.signal)].max():.4f}"
                 for p in protected_values(scenario) if p.signal in names]
    hardware = set(scenario.hardware_variables())
    real = [k for k, n in enumerate(names) if n in hardware]
    jump, at = largest_velocity_change(t, q[:, real])
    return (f"| {scenario_file.stem} | {switching} | {'; '.join(changes) or '—'} | {'; '.join(motion)} | "
            f"{'; '.join(protected) or '—'} | {jump:.3f} at {at:.2f} s | {task_error:.1e} |")


def main() -> int:
    """Print the markdown table of every requested scenario and switching mode."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="+", default=HYBRID, help="scenario names in uvms_core/scenarios")
    parser.add_argument("--switching", nargs="+", choices=("smooth", "abrupt"), default=["smooth", "abrupt"])
    parser.add_argument("--timeout", type=float, default=300.0, help="wall-time limit of one run (s)")
    args = parser.parse_args()
    if not RUN_SUITE.is_file():
        parser.error(f"no {RUN_SUITE}: run ./uvms setup first")
    print("| scenario | switching | state changes (s) | vehicle moving (s) | protected, recorded extreme | "
          "largest velocity change per tick | max task error |")
    print("|---|---|---|---|---|---|---|")
    for name in args.scenarios:
        for switching in args.switching:
            print(report(SCENARIOS / f"{name}.yaml", switching, args.timeout), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
