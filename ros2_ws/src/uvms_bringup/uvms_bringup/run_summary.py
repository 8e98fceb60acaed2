"""The main job's summary: what its bag recorded, judged by :mod:`uvms_core.outcome`, and where it is written.

:func:`summarise_bag` reads a run's bag (complete or truncated): guidance's
task error, closure residual, held ticks and guard crossings
(``/uvms/guidance_status``, one status per tick stamp: a tick answered
again counts once), the
operating-state changes, every active-chain revision, every ERROR status and
the nodes' published counts (``/diagnostics``), and the sim's final report.
The tick count is the sim's report, or, when the sim ended without one (a
reference timeout, a kill), the steps the bag recorded: distinct
``/uvms/joint_states`` stamps after the initial state.

:func:`write_summary` writes ``summary.json`` first, then ``summary.txt``;
what cannot be written (a full disk, a read-only folder) is named on one
line, and the JSON goes to stderr when ``summary.json`` could not be written.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

from uvms_core.messages import FLAG_GUARD_CROSSING, FLAG_HOLD
from uvms_core.outcome import MAX_LISTED, ErrorStatus, hold_episodes, largest
from uvms_core.scenario import BoundsSpec
from uvms_mission.bag import bag_info, decode_messages
from uvms_mission.review.data import operating_state_labels, state_switches
from uvms_ros import topics
from uvms_ros.node_support import CountingNode

TICKS_FROM_SIM = "the sim's final report"
TICKS_FROM_BAG = "recorded joint states (no final report of the sim)"
ERROR_LEVEL = 2  # DiagnosticStatus.ERROR


@dataclass
class RunSummary:
    """What a run leaves in ``summary.json`` (times in s; errors and bounds in m or rad)."""

    scenario: str
    outcome: str
    ok: bool
    exit_code: int = 1
    faults: list[str] = field(default_factory=list)     # why a run that reached its end is not complete
    ticks: int = 0
    ticks_source: str = TICKS_FROM_SIM
    max_task_error: float = math.nan
    max_closure_residual: float = math.nan
    task_bound: float = BoundsSpec().task              # the scenario's bounds.task
    closure_bound: float = BoundsSpec().closure        # the scenario's bounds.closure
    held_ticks: int = 0
    hold_episodes: list[str] = field(default_factory=list)  # consecutive held ticks, first MAX_LISTED
    guard_crossing_ticks: int = 0       # ticks whose plan reached a protected value (FLAG_GUARD_CROSSING)
    error_statuses: list[ErrorStatus] = field(default_factory=list)   # every ERROR on /diagnostics
    chain_revisions: list[dict[str, object]] = field(default_factory=list)  # every /uvms/active_chain recorded
    operating_states: list[str] = field(default_factory=list)   # every /uvms/operating_state recorded
    state_switches: int = 0             # state changes between consecutive ones (the review's KPI)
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
        out += [f"fault: {fault}" for fault in self.faults]
        out += [f"restart: {entry}" for entry in self.restarts]
        out += [f"ticks: {self.ticks}" + ("" if self.ticks_source == TICKS_FROM_SIM else f" ({self.ticks_source})")
                + f"   max task error: {self.max_task_error:.3g} (bound {self.task_bound:g})   "
                f"max closure residual: {self.max_closure_residual:.3g} (bound {self.closure_bound:g})   "
                f"held ticks: {self.held_ticks}   guard crossings: {self.guard_crossing_ticks}"]
        out += [f"  held {episode}" for episode in self.hold_episodes]
        out += [f"ERROR {status.node} at t = {status.stamp:.9g} s: {status.message}"
                + (f" {status.values}" if status.values else "") for status in self.error_statuses]
        out.append("active-chain revisions: " + (", ".join(
            f"{entry['revision']} ({entry['scenario_name']!r}, {entry['messages']} messages)"
            for entry in self.chain_revisions) or "none"))
        out.append(f"operating states: {len(self.operating_states)} recorded, {self.state_switches} switches")
        out += [f"  {state}" for state in self.operating_states]
        out.append(f"wall time: {self.wall_time:.3f} s stepping, {self.total_wall_time:.3f} s in all; "
                   f"real-time factor {self.real_time_factor:.1f}")
        out.append(f"bag {self.bag}: {sum(self.topic_counts.values())} messages on {len(self.topic_counts)} topics, "
                   f"{'complete' if self.bag_complete else 'TRUNCATED (python -m uvms_mission.bag recover <bag>)'}")
        out += [f"  {topic:32} {count:8d}" for topic, count in sorted(self.topic_counts.items())]
        lost = ", ".join(f"{topic} {count}" for topic, count in sorted(self.messages_lost.items())) or "none"
        out.append(f"publisher counts of {', '.join(self.counted_nodes) or 'no node'}: "
                   f"{sum(self.published_counts.values())} published, lost in the bag: {lost}")
        return out


def _stamp(header: object) -> int:
    """A ``std_msgs/Header`` stamp in ns."""
    stamp = header.stamp  # type: ignore[attr-defined]
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _level(status: object) -> int:
    """The level of a decoded ``DiagnosticStatus`` (a byte or an int, by decoder)."""
    level = status.level  # type: ignore[attr-defined]
    return int.from_bytes(level, "little") if isinstance(level, bytes) else int(level)


def summarise_bag(summary: RunSummary, bag_dir: Path, namespace: str = "") -> None:
    """Fill ``summary`` from the bag of a run in ``namespace`` (works on a truncated bag)."""
    info = bag_info(bag_dir)
    summary.bag, summary.bag_complete = str(info.path), info.complete
    summary.topic_counts = {topic.name: topic.message_count for topic in info.topics}
    status_topic, state_topic, diagnostics_topic, chain_topic, joints_topic = (
        topics.qualified(topic, namespace) for topic in (topics.GUIDANCE_STATUS, topics.OPERATING_STATE,
                                                          topics.DIAGNOSTICS, topics.ACTIVE_CHAIN,
                                                          topics.JOINT_STATES))
    statuses: dict[int, tuple[float, float, bool, str]] = {}  # by stamp: task error, residual, held, message
    crossing: dict[int, bool] = {}                            # by stamp: FLAG_GUARD_CROSSING
    revisions: dict[tuple[int, str], int] = {}
    joint_stamps: set[int] = set()
    state_times: list[float] = []                             # s, of each operating-state message
    state_labels: list[dict[str, str]] = []                   # its system → state name
    sim_ticks: int | None = None
    for message, decoded in decode_messages(bag_dir):
        if message.topic == status_topic:
            statuses[_stamp(decoded.header)] = (decoded.task_error, decoded.closure_residual,
                                                bool(decoded.flags & FLAG_HOLD), decoded.message)
            crossing[_stamp(decoded.header)] = bool(decoded.flags & FLAG_GUARD_CROSSING)
        elif message.topic == joints_topic:
            joint_stamps.add(_stamp(decoded.header))
        elif message.topic == chain_topic:
            key = (int(decoded.revision), str(decoded.scenario_name))
            revisions[key] = revisions.get(key, 0) + 1
        elif message.topic == state_topic:
            states = ", ".join(f"{s.system}: {s.state_name}" for s in decoded.systems)
            summary.operating_states.append(f"revision {decoded.chain_revision}: {states}")
            state_times.append(_stamp(decoded.header) * 1e-9)
            state_labels.append(operating_state_labels(decoded))
        elif message.topic == diagnostics_topic:
            for status in decoded.status:
                values = {kv.key: kv.value for kv in status.values}
                if _level(status) >= ERROR_LEVEL:
                    summary.error_statuses.append(ErrorStatus(status.name.split(":")[0], status.message, values,
                                              _stamp(decoded.header) / 1e9))
                if status.message == CountingNode.PUBLISHED:
                    summary.counted_nodes.append(status.name.split(":")[0])
                    for topic, count in values.items():
                        summary.published_counts[topic] = summary.published_counts.get(topic, 0) + int(count)
                if "real_time_factor" in values:
                    sim_ticks = int(values["ticks"])
                    summary.wall_time = float(values["wall_time"])
                    summary.real_time_factor = float(values["real_time_factor"])
    summary.messages_lost = {topic: count - summary.topic_counts.get(topic, 0)
                             for topic, count in summary.published_counts.items()
                             if count > summary.topic_counts.get(topic, 0)}
    if sim_ticks is not None:
        summary.ticks, summary.ticks_source = sim_ticks, TICKS_FROM_SIM
    else:  # the initial state, then one joint state per step
        summary.ticks, summary.ticks_source = max(0, len(joint_stamps) - 1), TICKS_FROM_BAG
    ordered = [statuses[stamp] for stamp in sorted(statuses)]
    summary.max_task_error = largest(error for error, _, _, _ in ordered)
    summary.max_closure_residual = largest(residual for _, residual, _, _ in ordered)
    summary.held_ticks = sum(held for _, _, held, _ in ordered)
    summary.guard_crossing_ticks = sum(crossing.values())
    episodes = hold_episodes((stamp / 1e9, statuses[stamp][2], statuses[stamp][3]) for stamp in sorted(statuses))
    summary.hold_episodes = [episode.describe() for episode in episodes[:MAX_LISTED]]
    if len(episodes) > MAX_LISTED:
        summary.hold_episodes.append(f"... and {len(episodes) - MAX_LISTED} more episodes")
    summary.state_switches = len(state_switches(state_times, state_labels))
    summary.chain_revisions = [{"revision": revision, "scenario_name": name, "messages": count}
                               for (revision, name), count in revisions.items()]


def write_summary(run_dir: Path, summary: RunSummary) -> bool:
    """``summary.json`` then ``summary.txt`` into ``run_dir``; False (after a one-line error on stderr, and
    the JSON itself on stderr if ``summary.json`` failed) when either could not be written."""
    document = json.dumps(asdict(summary), indent=2, allow_nan=True) + "\n"
    written = True
    for name, text in (("summary.json", document), ("summary.txt", "\n".join(summary.lines()) + "\n")):
        path = run_dir / name
        try:
            path.write_text(text)
        except OSError as error:
            written = False
            print(f"run_suite: cannot write {path}: {error.strerror or error}", file=sys.stderr)
            try:
                path.unlink(missing_ok=True)  # no truncated file beside the error
            except OSError:
                pass
            if name == "summary.json":
                print(f"run_suite: the summary, not written to {path}:\n{document}", file=sys.stderr, end="")
    return written
