"""The main job: run a scenario end to end through the suite's nodes and record it to MCAP.

Each node runs as its own process, started from the executable that
``ros2 run`` would start (``<prefix>/lib/<package>/<executable>``) with the
parameter file its package installs and ``-p scenario:=<file>``; the recorder
writes every suite topic to ``<run>/bag``. In lockstep the sim advances one
step per reference and exits 0 after the scenario's last step: that is the
end of the run. Then mission and guidance get SIGINT, the recorder last. A
node that dies before (or the sim ending with an error, or ``--timeout``)
ends the run with a message naming it; the bag stays readable. Every node
is started with the parent-death signal (:mod:`uvms_bringup.processes`): a
``run_suite`` killed with SIGKILL takes its nodes with it. The run folder
is checked at start (created, 1 MiB written and synced: a read-only or full
file system is refused on one line, exit 2). The summary
(``summary.json`` and ``summary.txt`` in the run folder, also printed;
:mod:`uvms_bringup.run_summary`) holds the max task error and closure
residual (from ``/uvms/guidance_status``) against the scenario's
``bounds``, the held ticks, every ERROR status and active-chain revision,
the operating-state changes, wall time and real-time factor, and the bag's
count check: mission, guidance, sim and the scene view report on
``/diagnostics`` how many messages they published per topic when they stop
(:class:`~uvms_ros.node_support.CountingNode`); a completed run whose bag
holds fewer on any topic, or lacks a node's report, is not ok. A run that
reached its end is ``run complete`` (exit 0) or ``completed with faults``
(exit 5) by the rule of :mod:`uvms_core.outcome`.

With ``--compose`` mission, guidance and sim run in one process
(``uvms_bringup suite_container``, same nodes and parameters) whose exit ends the
run; the recorder and the scene view (observers: nothing of the tick waits
for them; ``--no-view`` runs without the view) stay processes of their own. The topics and the recorded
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
(exit 6, :data:`~uvms_core.outcome.EXIT_FOREIGN_PUBLISHERS`).
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Sequence

from ament_index_python.packages import PackageNotFoundError, get_package_prefix, get_package_share_directory

from uvms_bringup.isolation import DISCOVERY_CHOICES, DOMAIN_CHOICES, domain_option, isolate
from uvms_bringup.processes import spawn
from uvms_bringup.run_summary import RunSummary, summarise_bag, write_summary
from uvms_bringup.suite import (
    CONTAINER,
    RECORDER,
    RESTARTABLE,
    SCENE_VIEW,
    SIM,
    SuiteNode,
    node_arguments,
    suite_nodes,
)
from uvms_core.outcome import EXIT_BAD_INPUT, EXIT_FAILED, judged, run_faults
from uvms_core.scenario import ScenarioError, ScenarioSpec, load_scenario
from uvms_core.scene_builder import build_scene
from uvms_mission.bag import BagError
from uvms_mission.review import ReviewError, kpi_table, review
from uvms_ros import topics
from uvms_ros.node_support import EXIT_BAD_CONFIGURATION, StopRequest
from uvms_sim.dynamics.parameters import scenario_plant_parameters


def node_command(node: SuiteNode) -> list[str]:
    """The command line ``ros2 run`` would start for ``node``: its installed executable with its
    package's parameter file, then the run's overrides."""
    prefix = Path(get_package_prefix(node.package))
    return [str(prefix / "lib" / node.package / node.executable), *node_arguments(node)]


def container_command(scenario: str, executor: str | None, switching: str | None, plant: str | None,
                      view: bool = True) -> list[str]:
    """The command line of ``uvms_bringup suite_container`` hosting mission, guidance and sim for a run
    (with ``view``, a run whose scene view is a process of its own)."""
    package, executable = CONTAINER.split("/")
    command = [str(Path(get_package_prefix(package)) / "lib" / package / executable), "--scenario", scenario]
    for option, value in (("--executor", executor), ("--switching", switching), ("--plant", plant)):
        command += [option, value] if value is not None else []
    return command + ([] if view else ["--no-view"])


COUNTING_NODES = ("uvms_mission", "uvms_guidance", "uvms_sim")  # their published counts close a clean run
VIEW_NODE = "uvms_scene_view"  # counted too when the run has the scene view
DEFAULT_SCENARIO = Path("ros2_ws") / "src" / "uvms_core" / "scenarios" / "7.1.1.yaml"
RECORDER_STOP_WITHIN = StopRequest(quiet=0.5).stop_within  # s the recorder may take at Ctrl-C (drain, close)
MAX_RESTARTS = 3   # restarts of one node in a run (--restart)
STOP_GRACE = 0.5   # s between the sim's end and stopping the other nodes (last messages reach the recorder)
POLL = 0.05        # s between process checks
PROBE_BYTES = 1 << 20  # written (and removed) in the run folder at start: a folder without 1 MiB free is refused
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


def checked_scenario(scenario: Path, plant: str | None) -> ScenarioSpec:
    """The spec of the scenario at ``scenario``, validated whole before any node starts, as each node
    validates it at its start: loaded within the limits of :mod:`uvms_core.scenario.limits`, its
    scene built once (URDFs checked, then read; circuits closed) and, for a dynamic plant (``plant``,
    the ``--plant`` option, else the scenario's ``plant.model``), its plant parameters validated.
    :class:`ScenarioError` otherwise."""
    loaded = build_scene(load_scenario(scenario)).scenario
    if (plant or loaded.spec.plant.model) == "dynamic":
        scenario_plant_parameters(loaded)
    return loaded.spec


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
                processes[name] = spawn(restart[name])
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
    parser.add_argument("--no-view", action="store_true",
                        help="run without the scene view (no /uvms/scene_markers and /robot_description)")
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
        spec = checked_scenario(scenario, args.plant)
        name, bounds = spec.name, spec.bounds
        stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
        run_dir = args.output if args.output is not None else Path("runs") / f"{scenario.stem}-{stamp}"
        bag_dir = run_dir / "bag"
        commands = {node.name: [*node_command(node), *topics.namespace_arguments(namespace)]
                    for node in suite_nodes(str(scenario), str(bag_dir), args.executor, args.switching, args.plant,
                                            restarts=args.restart, view=not args.no_view)}
        recorder = {RECORDER: commands.pop(RECORDER)}
        view = {SCENE_VIEW: commands.pop(SCENE_VIEW)} if SCENE_VIEW in commands else {}
        if args.compose:
            commands = {CONTAINER: [*container_command(str(scenario), args.executor, args.switching, args.plant,
                                                       not args.no_view),
                                    *(["--ros-args", *topics.namespace_arguments(namespace)] if namespace else [])]}
        commands = {**view, **commands}  # the scene view is an observer: its own process in every layout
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
    unwritable = check_output_folder(run_dir)
    if unwritable:
        print(f"run_suite: {unwritable}", file=sys.stderr)
        return EXIT_BAD_INPUT
    isolation = isolate(args.domain, args.discovery, namespace)
    if isinstance(isolation, int):
        return isolation
    reservation, discovery_range = isolation  # the reservation holds the domain until the job ends
    # The recorder starts first and stops last, so it sees the whole run.
    recording = {n: spawn(c) for n, c in recorder.items()}
    processes = {n: spawn(c) for n, c in commands.items()}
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
                         task_bound=bounds.task, closure_bound=bounds.closure,
                         ros_domain=reservation.domain, discovery_range=discovery_range)
    try:
        summarise_bag(summary, bag_dir, namespace)
    except BagError as error:
        ok, summary.outcome = False, f"{outcome}; bag {bag_dir} unreadable: {error}"
    judge_run(summary, ok, COUNTING_NODES + ((VIEW_NODE,) if view else ()))
    written = write_summary(run_dir, summary)
    print("\n".join(summary.lines()))
    print(f"run folder: {run_dir}")
    reviewed = True
    if not args.no_review and summary.bag_complete:
        reviewed = _review(run_dir, scenario, not args.no_animation)
    return summary.exit_code if reviewed and written else EXIT_FAILED


def check_output_folder(run_dir: Path) -> str | None:
    """Why the run folder cannot take the run (it cannot be created, or :data:`PROBE_BYTES` cannot be
    written and synced to it: a read-only or full file system); None when it can."""
    probe = run_dir / ".write-probe"
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        with open(probe, "wb") as handle:
            handle.write(bytes(PROBE_BYTES))
            handle.flush()
            os.fsync(handle.fileno())
    except OSError as error:
        return f"cannot write to the run folder {run_dir}: {error.strerror or error} (choose another --output)"
    finally:
        try:
            probe.unlink(missing_ok=True)
        except OSError:
            pass
    return None


def judge_run(summary: RunSummary, reached_end: bool, counting: Sequence[str] = COUNTING_NODES) -> None:
    """Set the outcome, ``ok``, faults and exit code of a filled ``summary``.

    A run that did not reach its end keeps its outcome (exit 1). One that did
    fails (exit 1) when its bag is incomplete, lacks messages the nodes
    published or the published counts of a node of ``counting``; otherwise it is judged by
    :func:`uvms_core.outcome.run_faults` plus every restart of a node that died
    (``run complete``, exit 0, or ``completed with faults``, exit 5). The faults
    are listed in every case.
    """
    summary.faults = run_faults(summary.held_ticks, summary.guard_crossing_ticks, summary.max_task_error,
                                summary.max_closure_residual, summary.task_bound, summary.closure_bound,
                                summary.error_statuses)
    # A node that died mid-run is a fault even when its restart (--restart) let the run end as planned.
    summary.faults += [f"restart: {entry}" for entry in summary.restarts]
    uncounted = sorted(set(counting) - set(summary.counted_nodes))
    summary.ok, summary.exit_code = False, EXIT_FAILED
    if not reached_end:
        return
    if not summary.bag_complete:
        summary.outcome = f"{summary.outcome}, but the bag is incomplete"
    elif summary.messages_lost or uncounted:
        summary.outcome = (f"{summary.outcome}, but the bag lacks messages the nodes published: "
                           f"{summary.messages_lost}" if summary.messages_lost
                           else f"{summary.outcome}, but no published counts from {uncounted}")
    else:
        summary.outcome, summary.exit_code = judged(summary.faults)
        summary.ok = not summary.faults


def _review(run_dir: Path, scenario: Path, animation: bool) -> bool:
    """Review the run's bag into ``<run>/review`` and print its KPI table; False when it fails."""
    try:
        result = review(run_dir / "bag", run_dir / "review", scenario, animation=animation)
    except (ReviewError, OSError) as error:  # OSError: the run folder full or read-only by now
        print(f"review failed: {error}", file=sys.stderr)
        return False
    print(kpi_table(result.kpis))
    print(f"review report: {result.report}")
    return True


def entry_point() -> None:
    """Console-script entry of ``ros2 run uvms_bringup run_suite``."""
    raise SystemExit(main())
