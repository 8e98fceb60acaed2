"""The main job: run a scenario end to end through the suite's nodes and record it to MCAP.

Each node runs as its own process, started from the executable that
``ros2 run`` would start (``<prefix>/lib/<package>/<executable>``) with the
parameter file its package installs and ``-p scenario:=<file>``; the recorder
writes every suite topic to ``<run>/bag``. In lockstep the sim advances one
step per reference and exits 0 after the scenario's last step: that is the
end of the run. Then mission and guidance get SIGINT, the recorder last. A
node that dies before (or the sim ending with an error, or ``--timeout``)
ends the run with a message naming it; the bag stays readable. The summary
(``summary.txt`` and ``summary.json`` in the run folder, also printed) holds
the max task error and closure residual (from ``/uvms/guidance_status``), the
operating-state changes, wall time and real-time factor, and the bag's count
check: mission, guidance and sim report on ``/diagnostics`` how many messages
they published per topic when they stop
(:class:`~uvms_ros.node_support.CountingNode`); a completed run whose bag
holds fewer on any topic, or lacks a node's report, is not ok.

With ``--compose`` mission, guidance and sim run in one process
(``uvms_bringup suite_container``, same nodes and parameters) whose exit ends the
run; the recorder stays a process of its own. The topics and the recorded
numbers are the same; a lockstep tick no longer wakes three processes in turn.
With ``--restart`` a mission or guidance that dies mid-run is started again
(the sim sends the waiting tick again until it answers) and the summary lists
each restart; the sim and the recorder are not restarted (the plant's state
and the open bag die with them), so their death still ends the run.
``--restart`` with ``--compose`` is refused: the container is one process.

The run's nodes talk on a ROS domain of the job's own with localhost
discovery unless told otherwise (``--domain``, ``--discovery``;
:mod:`uvms_bringup.isolation`); the summary names the domain. A job that
finds publishers it did not start on its topics refuses to run
(:data:`~uvms_bringup.isolation.EXIT_FOREIGN_PUBLISHERS`).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Sequence

from ament_index_python.packages import PackageNotFoundError, get_package_prefix, get_package_share_directory

from uvms_bringup.isolation import DISCOVERY_CHOICES, DOMAIN_CHOICES, domain_option, isolate
from uvms_bringup.suite import CONTAINER, RECORDER, RESTARTABLE, SIM, SuiteNode, node_arguments, suite_nodes
from uvms_core.messages import FLAG_GUARD_CROSSING, FLAG_HOLD
from uvms_core.scenario import ScenarioError, load_scenario
from uvms_core.scene_builder import build_scene
from uvms_mission.bag import BagError, bag_info, decode_messages
from uvms_mission.review import ReviewError, kpi_table, review
from uvms_ros import topics
from uvms_ros.node_support import EXIT_BAD_CONFIGURATION, CountingNode, StopRequest
from uvms_sim.dynamics.parameters import scenario_plant_parameters


def node_command(node: SuiteNode) -> list[str]:
    """The command line ``ros2 run`` would start for ``node``: its installed executable with its
    package's parameter file, then the run's overrides."""
    prefix = Path(get_package_prefix(node.package))
    return [str(prefix / "lib" / node.package / node.executable), *node_arguments(node)]


def container_command(scenario: str, executor: str | None, switching: str | None, plant: str | None) -> list[str]:
    """The command line of ``uvms_bringup suite_container`` hosting mission, guidance and sim for a run."""
    package, executable = CONTAINER.split("/")
    command = [str(Path(get_package_prefix(package)) / "lib" / package / executable), "--scenario", scenario]
    for option, value in (("--executor", executor), ("--switching", switching), ("--plant", plant)):
        command += [option, value] if value is not None else []
    return command


COUNTING_NODES = ("uvms_mission", "uvms_guidance", "uvms_sim")  # their published counts close a clean run
DEFAULT_SCENARIO = Path("ros2_ws") / "src" / "uvms_core" / "scenarios" / "7.1.1.yaml"
RECORDER_STOP_WITHIN = StopRequest(quiet=0.5).stop_within  # s the recorder may take at Ctrl-C (drain, close)
MAX_RESTARTS = 3   # restarts of one node in a run (--restart)
STOP_GRACE = 0.5   # s between the sim's end and stopping the other nodes (last messages reach the recorder)
POLL = 0.05        # s between process checks
SIGNAL_NAMES = {-s.value: s.name for s in signal.Signals}


def _stop(processes: dict[str, subprocess.Popen[bytes]], timeout: float = 5.0) -> None:
    """SIGINT every node (as Ctrl-C would), then kill what did not stop."""
    for process in processes.values():
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    deadline = time.monotonic() + timeout
    for process in processes.values():
        try:
            process.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def describe_exit(code: int) -> str:
    """``exit code 3`` or ``killed by SIGKILL`` for a Popen return code."""
    return f"killed by {SIGNAL_NAMES.get(code, f'signal {-code}')}" if code < 0 else f"exit code {code}"


def resolve_scenario(argument: Path | None) -> Path:
    """The scenario file: ``--scenario``, else 7.1.1 of the repository ($UVMS_ROOT or the working
    directory), else the copy ``uvms_guidance`` installs in its share folder."""
    if argument is not None:
        return argument.resolve()
    roots = [Path(os.environ["UVMS_ROOT"])] if os.environ.get("UVMS_ROOT") else []
    roots.append(Path.cwd())
    for root in roots:
        if (root / DEFAULT_SCENARIO).is_file():
            return (root / DEFAULT_SCENARIO).resolve()
    return Path(get_package_share_directory("uvms_core")) / "scenarios" / DEFAULT_SCENARIO.name


def checked_scenario_name(scenario: Path, plant: str | None) -> str:
    """The name of the scenario at ``scenario``, validated whole before any node starts, as each node
    validates it at its start: loaded within the limits of :mod:`uvms_core.scenario.limits`, its
    scene built once (URDFs checked, then read; circuits closed) and, for a dynamic plant (``plant``,
    the ``--plant`` option, else the scenario's ``plant.model``), its plant parameters validated.
    :class:`ScenarioError` otherwise."""
    loaded = build_scene(load_scenario(scenario)).scenario
    if (plant or loaded.spec.plant.model) == "dynamic":
        scenario_plant_parameters(loaded)
    return loaded.spec.name


@dataclass
class RunSummary:
    """What a run leaves in ``summary.json`` (times in s; errors in m or rad)."""

    scenario: str
    outcome: str
    ok: bool
    ticks: int = 0
    max_task_error: float = math.nan
    max_closure_residual: float = math.nan
    held_ticks: int = 0
    guard_crossing_ticks: int = 0       # ticks whose plan reached a protected value (FLAG_GUARD_CROSSING)
    operating_state_changes: list[str] = field(default_factory=list)
    wall_time: float = math.nan         # of the sim's stepping (first tick to last)
    total_wall_time: float = math.nan   # of the whole job, start-up and shut-down included
    real_time_factor: float = math.nan  # simulated time / stepping wall time
    bag: str = ""
    bag_complete: bool = False
    topic_counts: dict[str, int] = field(default_factory=dict)
    published_counts: dict[str, int] = field(default_factory=dict)  # per topic, summed over the nodes' reports
    counted_nodes: list[str] = field(default_factory=list)          # nodes whose published counts are in the bag
    messages_lost: dict[str, int] = field(default_factory=dict)     # published − recorded, where positive
    restarts: list[str] = field(default_factory=list)               # nodes restarted mid-run (--restart)
    ros_domain: int = -1                # ROS_DOMAIN_ID of the run's nodes (-1: none started)
    discovery_range: str = ""           # their ROS_AUTOMATIC_DISCOVERY_RANGE

    def lines(self) -> list[str]:
        """The human-readable summary."""
        out = [f"scenario: {self.scenario}", f"outcome: {self.outcome}"]
        out += [f"ROS domain: {self.ros_domain} ({self.discovery_range} discovery)"] if self.ros_domain >= 0 else []
        out += [f"restart: {entry}" for entry in self.restarts]
        out += [f"ticks: {self.ticks}   max task error: {self.max_task_error:.3g}   "
                f"max closure residual: {self.max_closure_residual:.3g}   held ticks: {self.held_ticks}   "
                f"guard crossings: {self.guard_crossing_ticks}",
                f"operating-state changes: {len(self.operating_state_changes)}"]
        out += [f"  {change}" for change in self.operating_state_changes]
        out.append(f"wall time: {self.wall_time:.3f} s stepping, {self.total_wall_time:.3f} s in all; "
                   f"real-time factor {self.real_time_factor:.1f}")
        out.append(f"bag {self.bag}: {sum(self.topic_counts.values())} messages on {len(self.topic_counts)} topics, "
                   f"{'complete' if self.bag_complete else 'TRUNCATED (python -m uvms_mission.bag recover <bag>)'}")
        out += [f"  {topic:32} {count:8d}" for topic, count in sorted(self.topic_counts.items())]
        lost = ", ".join(f"{topic} {count}" for topic, count in sorted(self.messages_lost.items())) or "none"
        out.append(f"publisher counts of {', '.join(self.counted_nodes) or 'no node'}: "
                   f"{sum(self.published_counts.values())} published, lost in the bag: {lost}")
        return out


def summarise_bag(summary: RunSummary, bag_dir: Path, namespace: str = "") -> None:
    """Fill ``summary`` from the bag of a run in ``namespace`` (works on a truncated bag)."""
    info = bag_info(bag_dir)
    summary.bag, summary.bag_complete = str(info.path), info.complete
    summary.topic_counts = {topic.name: topic.message_count for topic in info.topics}
    status_topic, state_topic, diagnostics_topic = (
        topics.qualified(topic, namespace) for topic in (topics.GUIDANCE_STATUS, topics.OPERATING_STATE,
                                                          topics.DIAGNOSTICS))
    task_errors, residuals = [], []
    for message, decoded in decode_messages(bag_dir):
        if message.topic == status_topic:
            task_errors.append(decoded.task_error)
            residuals.append(decoded.closure_residual)
            summary.held_ticks += bool(decoded.flags & FLAG_HOLD)
            summary.guard_crossing_ticks += bool(decoded.flags & FLAG_GUARD_CROSSING)
        elif message.topic == state_topic:
            states = ", ".join(f"{s.system}: {s.state_name}" for s in decoded.systems)
            summary.operating_state_changes.append(f"revision {decoded.chain_revision}: {states}")
        elif message.topic == diagnostics_topic:
            for status in decoded.status:
                values = {kv.key: kv.value for kv in status.values}
                if status.message == CountingNode.PUBLISHED:
                    summary.counted_nodes.append(status.name.split(":")[0])
                    for topic, count in values.items():
                        summary.published_counts[topic] = summary.published_counts.get(topic, 0) + int(count)
                if "real_time_factor" in values:
                    summary.ticks = int(values["ticks"])
                    summary.wall_time = float(values["wall_time"])
                    summary.real_time_factor = float(values["real_time_factor"])
    summary.messages_lost = {topic: count - summary.topic_counts.get(topic, 0)
                             for topic, count in summary.published_counts.items()
                             if count > summary.topic_counts.get(topic, 0)}
    summary.max_task_error = max(task_errors, default=math.nan)
    summary.max_closure_residual = max(residuals, default=math.nan)


def _supervise(processes: dict[str, subprocess.Popen[bytes]], ends_run: str, timeout: float,
               restart: dict[str, list[str]], restarts: list[str]) -> tuple[bool, str]:
    """Wait for ``ends_run`` to end the run; (ok, outcome) naming the node that ended it otherwise.

    A node of ``restart`` (name → command) that dies is started again (its new
    process replaces the old one in ``processes``), at most
    :data:`MAX_RESTARTS` times, unless it refused its parameters (exit 2:
    it would again); each restart is listed in ``restarts``.
    """
    started = time.monotonic()
    deadline = started + timeout
    restarted = {name: 0 for name in restart}
    while time.monotonic() < deadline:
        for name, process in list(processes.items()):
            code = process.poll()
            if code is None:
                continue
            if name == ends_run and code == 0:
                return True, "run complete"
            if name == ends_run and code > 0:
                return False, f"{name} ended the run with {describe_exit(code)} (its /diagnostics say why)"
            if name in restart and code != EXIT_BAD_CONFIGURATION and restarted[name] < MAX_RESTARTS:
                restarted[name] += 1
                restarts.append(f"{name} restarted {time.monotonic() - started:.2f} s into the job "
                                f"({describe_exit(code)})")
                print(f"run_suite: {restarts[-1]}", flush=True)
                processes[name] = subprocess.Popen(restart[name])
                continue
            return False, f"node {name} died mid-run ({describe_exit(code)}); run stopped"
        time.sleep(POLL)
    return False, f"run did not end within --timeout {timeout:g} s; stopped"


def main(argv: Sequence[str] | None = None) -> int:
    """Run a scenario end to end; print and store the summary; 0 when the run completed."""
    parser = argparse.ArgumentParser(prog="run_suite", description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=None,
                        help=f"scenario file (default {DEFAULT_SCENARIO} of the repository)")
    parser.add_argument("--output", type=Path, default=None,
                        help="run folder (default runs/<scenario>-<UTC time>); the bag goes to <run>/bag")
    parser.add_argument("--timeout", type=float, default=300.0, help="wall-time limit of the run in s (default 300)")
    parser.add_argument("--executor", choices=("single_threaded", "events"), default=None,
                        help="executor of every node (default: each node's parameter file)")
    parser.add_argument("--switching", choices=("smooth", "abrupt"), default=None,
                        help="the mission's switching at state changes (default: its parameter file, smooth)")
    parser.add_argument("--plant", choices=("kinematic", "dynamic"), default=None,
                        help="the sim's plant (default: the scenario's plant.model, kinematic if absent)")
    parser.add_argument("--compose", action="store_true",
                        help="run mission, guidance and sim in one process (uvms_bringup suite_container, faster "
                             "lockstep); the recorder stays a process of its own")
    parser.add_argument("--restart", action="store_true",
                        help="restart mission or guidance when it dies mid-run (at most 3 times each); "
                             "the run resumes at the tick it was on (separate processes only: not with --compose)")
    parser.add_argument("--namespace", default="",
                        help="ROS namespace of every node of the run, e.g. rov1: topics /rov1/uvms/..., "
                             "/rov1/clock and /rov1/diagnostics, so that suites run side by side on one domain")
    parser.add_argument("--domain", default="auto", type=domain_option, metavar=DOMAIN_CHOICES.replace(" ", ""),
                        help="ROS domain of the run's nodes: auto (default: the lowest free one of 1..101, reserved "
                             "for the job), env (ROS_DOMAIN_ID as set) or a number")
    parser.add_argument("--discovery", choices=DISCOVERY_CHOICES, default="localhost",
                        help="discovery range of the run's nodes: localhost (default: nothing announced on the "
                             "network), subnet (nodes on other hosts, docs/deployment.md) or env "
                             "(ROS_AUTOMATIC_DISCOVERY_RANGE as set)")
    parser.add_argument("--no-review", action="store_true", help="skip the review (plots, KPIs, report) of the run")
    parser.add_argument("--no-animation", action="store_true", help="review without the animation (faster)")
    args = parser.parse_args(argv)
    if not args.timeout > 0:
        parser.error(f"--timeout must be positive, got {args.timeout}")
    try:
        namespace = topics.normalise_namespace(args.namespace)
    except ValueError as error:
        parser.error(str(error))
    if args.compose and args.restart:
        parser.error("--restart cannot be combined with --compose: mission and guidance then share the "
                     "container's process, whose death ends the run; there is no process of theirs to restart")
    started = time.monotonic()
    try:
        scenario = resolve_scenario(args.scenario)
        name = checked_scenario_name(scenario, args.plant)
        stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
        run_dir = args.output if args.output is not None else Path("runs") / f"{scenario.stem}-{stamp}"
        bag_dir = run_dir / "bag"
        commands = {node.name: [*node_command(node), *topics.namespace_arguments(namespace)]
                    for node in suite_nodes(str(scenario), str(bag_dir), args.executor, args.switching, args.plant,
                                            restarts=args.restart)}
        recorder = {RECORDER: commands.pop(RECORDER)}
        if args.compose:
            commands = {CONTAINER: [*container_command(str(scenario), args.executor, args.switching, args.plant),
                                    *(["--ros-args", *topics.namespace_arguments(namespace)] if namespace else [])]}
        ends_run = CONTAINER if args.compose else SIM
        restart = {name: command for name, command in commands.items() if args.restart and name in RESTARTABLE}
    except PackageNotFoundError as error:
        print(f"run_suite: package {error} is not installed in this environment: "
              "run './uvms setup', then 'source scripts/env.sh'", file=sys.stderr)
        return 1
    except ScenarioError as error:
        print(f"run_suite: {error}", file=sys.stderr)
        return 2
    if bag_dir.exists() and any(bag_dir.iterdir()):
        parser.error(f"{bag_dir} already holds a bag; choose another --output")
    isolation = isolate(args.domain, args.discovery, namespace)
    if isinstance(isolation, int):
        return isolation
    reservation, discovery_range = isolation  # the reservation holds the domain until the job ends
    run_dir.mkdir(parents=True, exist_ok=True)
    # The recorder starts first and stops last, so it sees the whole run.
    recording = {n: subprocess.Popen(c) for n, c in recorder.items()}
    processes = {n: subprocess.Popen(c) for n, c in commands.items()}
    restarts: list[str] = []
    supervised = {**recording, **processes}  # restarted nodes replace their dead process here
    try:
        ok, outcome = _supervise(supervised, ends_run, args.timeout, restart, restarts)
        if ok:
            time.sleep(STOP_GRACE)
    finally:
        _stop({n: p for n, p in supervised.items() if n not in recording})
        _stop(recording, timeout=RECORDER_STOP_WITHIN + 1.0)  # it first takes what is still on its way
    summary = RunSummary(name, outcome, ok, total_wall_time=time.monotonic() - started, restarts=restarts,
                         ros_domain=reservation.domain, discovery_range=discovery_range)
    try:
        summarise_bag(summary, bag_dir, namespace)
    except BagError as error:
        summary.ok, summary.outcome = False, f"{outcome}; bag {bag_dir} unreadable: {error}"
    uncounted = sorted(set(COUNTING_NODES) - set(summary.counted_nodes))
    if ok and not summary.bag_complete:
        summary.ok, summary.outcome = False, f"{outcome}, but the bag is incomplete"
    elif ok and (summary.messages_lost or uncounted):
        summary.ok = False
        summary.outcome = (f"{outcome}, but the bag lacks messages the nodes published: {summary.messages_lost}"
                           if summary.messages_lost else f"{outcome}, but no published counts from {uncounted}")
    elif ok and summary.guard_crossing_ticks:
        summary.ok = False
        summary.outcome = (f"{outcome}, but {summary.guard_crossing_ticks} ticks planned a reference that reaches a "
                           "protected value (FLAG_GUARD_CROSSING; /diagnostics names it)")
    text = "\n".join(summary.lines())
    (run_dir / "summary.txt").write_text(text + "\n")
    (run_dir / "summary.json").write_text(json.dumps(asdict(summary), indent=2, allow_nan=True) + "\n")
    print(text)
    print(f"run folder: {run_dir}")
    if not args.no_review and summary.bag_complete:
        reviewed = _review(run_dir, scenario, not args.no_animation)
        summary.ok = summary.ok and reviewed
    return 0 if summary.ok else 1


def _review(run_dir: Path, scenario: Path, animation: bool) -> bool:
    """Review the run's bag into ``<run>/review`` and print its KPI table; False when it fails."""
    try:
        result = review(run_dir / "bag", run_dir / "review", scenario, animation=animation)
    except ReviewError as error:
        print(f"review failed: {error}", file=sys.stderr)
        return False
    print(kpi_table(result.kpis))
    print(f"review report: {result.report}")
    return True


def entry_point() -> None:
    """Console-script entry of ``ros2 run uvms_bringup run_suite``."""
    raise SystemExit(main())
