#!/usr/bin/env python3
"""Soak: the §7.1.1 task looped in real-time mode for a wall duration, with the memory and CPU of every node.

One long run, the node processes living through all of it: the recorder,
the sim (``mode: realtime``: one step per Δt of wall time, publishing
``/clock``), mission and guidance (``mode: realtime`` at 1/Δt Hz), started
as ``run_suite`` starts them, on a copy of the scenario whose task repeats
the §7.1.1 motion (2.2 m along x and back, twice, in 32 s) for as long as
the soak lasts. Every ``--interval`` s it samples each node's resident set
(``VmRSS`` of ``/proc/<pid>/status``) and CPU time (``utime + stime`` of
``/proc/<pid>/stat``); a probe counts the guidance statuses (held or not)
and the ERROR diagnostics. After ``--minutes`` of wall time everything gets
SIGINT (recorder last).

Memory growth of a node = RSS at the end − RSS after the warm-up
(``--warmup`` s: imports, scene build, DDS discovery and the first chunks of
the bag are done by then). The bound: growth ≤ ``--bound-mib`` MiB (default
16) per node over the soak. Exit 1 if any node exceeds it, dies, or guidance
stops answering. Otherwise the run is judged as the main job's
(:mod:`uvms_core.outcome`): ``passed`` (exit 0) only when no tick held after
guidance's first solved one, the errors are within the scenario's
``bounds`` and no ERROR status was seen; else ``completed with faults``
(exit 5, the faults listed). Run in ``./uvms shell`` (or after
``source scripts/env.sh``)::

    python scripts/soak.py --minutes 10

It loads the machine (a 100 Hz three-process loop plus the recorder): not
part of the default test run.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from uvms_bringup.run_suite import node_command as suite_node_command
from uvms_bringup.suite import SuiteNode
from uvms_core.guidance_core import FLAG_HOLD
from uvms_core.outcome import (
    COMPLETED_WITH_FAULTS,
    EXIT_COMPLETED_WITH_FAULTS,
    ErrorStatus,
    holds_after_first_solve,
    largest,
    run_faults,
)
from uvms_core.scenario import load_scenario
from uvms_ros.domains import session_domain

ROOT = Path(os.environ.get("UVMS_ROOT", Path(__file__).resolve().parents[1]))
SCENARIO = ROOT / "ros2_ws" / "src" / "uvms_core" / "scenarios" / "7.1.1.yaml"
LOOP = 32.0                    # s of the §7.1.1 task motion, repeated
PAGE_TICKS = os.sysconf("SC_CLK_TCK")
ERROR = 2


@dataclass
class Samples:
    """RSS (KiB) and CPU seconds of one process over time (wall s since the start)."""

    pid: int
    times: list[float] = field(default_factory=list)
    rss_kib: list[int] = field(default_factory=list)
    cpu_s: list[float] = field(default_factory=list)


def read_rss_kib(pid: int) -> int | None:
    """VmRSS of a process in KiB (None once it is gone)."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    match = re.search(r"^VmRSS:\s+(\d+)\s+kB", text, re.MULTILINE)
    return int(match.group(1)) if match else None


def read_cpu_seconds(pid: int) -> float | None:
    """utime + stime of a process in s (None once it is gone)."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()  # after "pid (comm) ": field 3 (state) is fields[0]
    return (int(fields[11]) + int(fields[12])) / PAGE_TICKS  # utime (14), stime (15)


def looped_scenario(folder: Path, wall_seconds: float) -> Path:
    """A copy of §7.1.1 whose task repeats its 32-s motion past ``wall_seconds`` (chain library beside it)."""
    loops = int(wall_seconds // LOOP) + 3  # the sim may run behind the wall clock: margin
    duration = loops * LOOP
    times = ", ".join(f"{8.0 * i:g}" for i in range(4 * loops + 1))
    positions = ", ".join("0.0" if i % 2 == 0 else "2.2" for i in range(4 * loops + 1))
    text = SCENARIO.read_text()
    text = text.replace("duration: 32.0", f"duration: {duration:g}")
    text = text.replace("times: [0.0, 8.0, 16.0, 24.0, 32.0]", f"times: [{times}]")
    text = text.replace("positions: [0.0, 2.2, 0.0, 2.2, 0.0]", f"positions: [{positions}]")
    if f"duration: {duration:g}" not in text or f"times: [{times}]" not in text:
        raise SystemExit(f"soak: {SCENARIO} no longer has the task this script loops")
    shutil.copytree(ROOT / "ros2_ws" / "src" / "uvms_core" / "chains", folder / "chains", dirs_exist_ok=True)
    (folder / "scenarios").mkdir(exist_ok=True)
    path = folder / "scenarios" / "7.1.1-looped.yaml"
    path.write_text(text)
    return path


def node_command(package: str, executable: str, params: str, *overrides: str) -> list[str]:
    """The node's installed command (:func:`uvms_bringup.run_suite.node_command`) with ``name:=value`` overrides."""
    return suite_node_command(SuiteNode(package, executable, params, dict(o.split(":=", 1) for o in overrides)))


class Probe:
    """Counts guidance statuses (held or not, largest errors), ERROR diagnostics and active-chain revisions
    (with the publishers the graph shows on the topic) in a thread of this process."""

    def __init__(self) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from uvms_msgs.msg import ActiveChain, GuidanceStatus

        from uvms_ros import topics

        self._rclpy = rclpy
        rclpy.init()
        self.node = rclpy.create_node("soak_probe")
        self.statuses = 0
        self.held = 0
        self.holds: list[bool] = []         # per status, in arrival order: held
        self.task_errors: list[float] = []
        self.residuals: list[float] = []
        self.errors: list[ErrorStatus] = []
        self.revisions: dict[int, set[str]] = {}  # revision → publishers on the topic when it arrived
        self.last_status = time.monotonic()
        self.node.create_subscription(GuidanceStatus, topics.GUIDANCE_STATUS, self._on_status, topics.live_stream_qos())
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diagnostics,
                                      topics.live_stream_qos())
        self._chain_topic = self.node.resolve_topic_name(topics.ACTIVE_CHAIN)
        self.node.create_subscription(ActiveChain, topics.ACTIVE_CHAIN, self._on_chain, topics.latched_qos())
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            while self._rclpy.ok():
                self._executor.spin_once(timeout_sec=0.1)
        except Exception:  # the context shut down under the wait: the end of the soak
            if self._rclpy.ok():
                raise

    def _on_status(self, msg) -> None:
        self.statuses += 1
        self.held += bool(msg.flags & FLAG_HOLD)
        self.holds.append(bool(msg.flags & FLAG_HOLD))
        self.task_errors.append(msg.task_error)
        self.residuals.append(msg.closure_residual)
        self.last_status = time.monotonic()

    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            level = status.level if isinstance(status.level, int) else int.from_bytes(status.level, "little")
            if level >= ERROR:
                self.errors.append(ErrorStatus(status.name.split(":")[0], status.message,
                                               {kv.key: kv.value for kv in status.values}))

    def _on_chain(self, msg) -> None:
        publishers = {f"{info.node_namespace.rstrip('/')}/{info.node_name}"
                      for info in self.node.get_publishers_info_by_topic(self._chain_topic)}
        self.revisions.setdefault(int(msg.revision), set()).update(publishers)

    def faults(self, task_bound: float, closure_bound: float) -> list[str]:
        """The main job's faults (:func:`uvms_core.outcome.run_faults`) of what the probe saw; holds count
        from guidance's first solved tick on."""
        solved = [error for error, held in zip(self.task_errors, self.holds) if not held]
        return run_faults(holds_after_first_solve(self.holds), 0, largest(solved),
                          largest(r for r, held in zip(self.residuals, self.holds) if not held),
                          task_bound, closure_bound, self.errors)

    def close(self) -> None:
        """Shut rclpy down, join the spinning thread and destroy the probe's node."""
        self._rclpy.try_shutdown()
        self._thread.join(timeout=5)
        self._executor.shutdown()
        self.node.destroy_node()


def mib(kib: float) -> float:
    """``kib`` KiB in MiB."""
    return kib / 1024.0


def slope_mib_per_minute(times: list[float], rss_kib: list[int]) -> float:
    """Least-squares slope of RSS over time (MiB per minute); 0 with fewer than two samples."""
    if len(times) < 2:
        return 0.0
    mean_t, mean_r = sum(times) / len(times), sum(rss_kib) / len(rss_kib)
    var = sum((t - mean_t) ** 2 for t in times)
    if var == 0.0:
        return 0.0
    return mib(sum((t - mean_t) * (r - mean_r) for t, r in zip(times, rss_kib)) / var) * 60.0


def main(argv: list[str] | None = None) -> int:
    """Run the looped scenario's nodes for the soak, sample their memory and CPU; 1 if any check fails."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=10.0, help="wall duration of the soak (default 10)")
    parser.add_argument("--interval", type=float, default=5.0, help="s between samples (default 5)")
    parser.add_argument("--warmup", type=float, default=None,
                        help="s after the start that growth is measured from (default 60, or 10%% of short soaks)")
    parser.add_argument("--bound-mib", type=float, default=16.0, help="allowed RSS growth per node, MiB (default 16)")
    parser.add_argument("--output", type=Path, default=None, help="folder for the bag and logs (default: temporary, "
                                                                    "removed at the end)")
    args = parser.parse_args(argv)
    if not args.minutes > 0 or not args.interval > 0:
        parser.error("--minutes and --interval must be positive")
    wall = args.minutes * 60.0
    warmup = args.warmup if args.warmup is not None else min(60.0, 0.1 * wall)
    if not 0 <= warmup < wall:
        parser.error(f"--warmup must be in [0, {wall:g}) s")
    if "uvms_msgs" not in os.environ.get("AMENT_PREFIX_PATH", ""):
        print("soak: the workspace environment is not sourced (run in './uvms shell' or source scripts/env.sh)",
              file=sys.stderr)
        return 2
    domain = session_domain()  # reserved (never domain 0, a live system's) while the soak runs, unless given
    folder = args.output or Path(tempfile.mkdtemp(prefix="uvms-soak-"))
    folder.mkdir(parents=True, exist_ok=True)
    scenario = looped_scenario(folder, wall)
    common = [f"scenario:={scenario}"]
    step = 0.01
    commands = {
        "recorder": node_command("uvms_mission", "recorder_node", "recorder.yaml", f"output:={folder / 'bag'}",
                                 "use_sim_time:=true"),
        "mission": node_command("uvms_mission", "mission_node", "mission.yaml", *common),
        "guidance": node_command("uvms_guidance", "guidance_node", "guidance.yaml", *common, "mode:=realtime",
                                 f"rate:={1.0 / step!r}", "stale_timeout:=0.1"),
        "sim": node_command("uvms_sim", "sim_node", "sim.yaml", *common, "mode:=realtime"),
    }
    print(f"soak: {args.minutes:g} min of {scenario.name} in real time (step {step} s), sampling every "
          f"{args.interval:g} s; growth measured after {warmup:g} s against {args.bound_mib:g} MiB per node; "
          f"ROS_DOMAIN_ID {domain.domain}; output {folder}", flush=True)
    probe = Probe()
    logs = {name: open(folder / f"{name}.log", "w") for name in commands}
    processes = {name: subprocess.Popen(command, stdout=logs[name], stderr=subprocess.STDOUT)
                 for name, command in commands.items()}
    samples = {name: Samples(process.pid) for name, process in processes.items()}
    started = time.monotonic()
    died: dict[str, int] = {}
    stalled = ""
    next_report = started + 60.0
    try:
        while (now := time.monotonic()) - started < wall:
            for name, process in processes.items():
                code = process.poll()
                if code is not None and name not in died:
                    died[name] = code
                rss, cpu = read_rss_kib(process.pid), read_cpu_seconds(process.pid)
                if rss is not None and cpu is not None:
                    samples[name].times.append(now - started)
                    samples[name].rss_kib.append(rss)
                    samples[name].cpu_s.append(cpu)
            if died:
                break
            if now - started > warmup and now - probe.last_status > 5.0:
                stalled = f"no guidance status for {now - probe.last_status:.1f} s"
                break
            if now >= next_report:
                next_report += 60.0
                line = ", ".join(f"{n} {mib(s.rss_kib[-1]):.1f} MiB" for n, s in samples.items() if s.rss_kib)
                print(f"  t = {now - started:5.0f} s: {line}; {probe.statuses} statuses ({probe.held} held)",
                      flush=True)
            time.sleep(max(0.0, min(args.interval, wall - (time.monotonic() - started))))
    finally:
        for name in ("sim", "mission", "guidance", "recorder"):
            process = processes[name]
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
                try:
                    process.wait(20)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
        for handle in logs.values():
            handle.close()
        probe.close()
    elapsed = time.monotonic() - started
    failed = False
    print(f"soak: {elapsed:.0f} s of wall time; guidance statuses {probe.statuses} ({probe.held} held, "
          f"{probe.statuses / max(elapsed, 1e-9):.1f}/s); ERROR diagnostics {len(probe.errors)}")
    for status in probe.errors[:20]:
        print(f"  ERROR {status.node}: {status.message} {status.values or ''}")
    print("soak: active-chain revisions: " + (", ".join(
        f"{revision} (published by {', '.join(sorted(publishers)) or 'unknown'})"
        for revision, publishers in sorted(probe.revisions.items())) or "none"))
    print(f"{'node':10} {'RSS start':>10} {'at warm-up':>11} {'end':>9} {'max':>9} {'growth':>9} {'bound':>8} "
          f"{'trend':>12} {'CPU avg':>8}  verdict")
    for name, s in samples.items():
        if len(s.times) < 2:
            print(f"{name:10} no samples")
            failed = True
            continue
        warm = next((i for i, t in enumerate(s.times) if t >= warmup), len(s.times) - 1)
        growth = mib(s.rss_kib[-1] - s.rss_kib[warm])
        cpu = 100.0 * (s.cpu_s[-1] - s.cpu_s[0]) / max(s.times[-1] - s.times[0], 1e-9)
        trend = slope_mib_per_minute(s.times[warm:], s.rss_kib[warm:])
        verdict = "ok" if growth <= args.bound_mib else "EXCEEDED"
        failed |= verdict != "ok"
        print(f"{name:10} {mib(s.rss_kib[0]):7.1f} MiB {mib(s.rss_kib[warm]):8.1f} MiB {mib(s.rss_kib[-1]):6.1f} MiB "
              f"{mib(max(s.rss_kib)):6.1f} MiB {growth:+6.2f} MiB {args.bound_mib:5.1f} MiB {trend:+6.3f} MiB/min "
              f"{cpu:6.1f} %  {verdict}")
    codes = {name: process.returncode for name, process in processes.items()}
    if died:
        print(f"soak: FAILED: node(s) ended before the soak did: {died} (logs in {folder})")
        failed = True
    if stalled:
        print(f"soak: FAILED: guidance stopped answering: {stalled} (logs in {folder})")
        failed = True
    if any(code != 0 for code in codes.values()):
        print(f"soak: exit codes after SIGINT: {codes}")
        failed = True
    bag = folder / "bag"
    if bag.is_dir():
        size = sum(f.stat().st_size for f in bag.iterdir())
        print(f"soak: bag {bag}: {size / 1e6:.1f} MB")
    bounds = load_scenario(scenario).spec.bounds
    faults = probe.faults(bounds.task, bounds.closure)
    for fault in faults:
        print(f"soak: fault: {fault}")
    verdict = "FAILED" if failed else COMPLETED_WITH_FAULTS if faults else "passed"
    print(f"soak: {verdict}: memory growth per node against {args.bound_mib:g} MiB")
    if args.output is None and not failed and not faults:
        shutil.rmtree(folder, ignore_errors=True)
    return 1 if failed else EXIT_COMPLETED_WITH_FAULTS if faults else 0


if __name__ == "__main__":
    raise SystemExit(main())
