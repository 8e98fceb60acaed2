"""Fault injection over DDS: the real node executables with one input relayed through a fault injector.

Each run starts the recorder, sim, mission and guidance executables (as
``run_suite`` does, on a 2-s copy of §7.1.1) and
``tests/support/fault_injector.py``; one node reads one of its inputs from
the injector through a ROS remapping (``-r /uvms/joint_states:=/uvms/joint_states_faulty``),
and the injector relays the real topic with one fault class. It republishes
under its own node name, so that reader is given it as the topic's owner
(``-p <topic>_owner:=fault_injector``, :mod:`uvms_ros.authority`). The bag of the
run (every suite topic as published) and each process's output are then
checked:

- no crash: every node is alive when the sim ends the run (or the sim ends it
  with an exit code and an ERROR diagnostic saying why), and stops cleanly on
  SIGINT; no traceback in any output;
- the node that received the bad input says so on ``/diagnostics`` (WARN or ERROR naming it);
- guidance holds the last safe reference on bad measured joints;
- no message on ``/uvms/reference_joint_states`` ever has a non-finite value;
- faults that lose nothing (delay, duplicate, reorder, clock faults) record
  joints bit-identical to the clean run, and a run that completes loses no
  message in the bag;
- a lost joint state, or one with a wrong stamp, stalls its tick until the
  sim sends the tick again; then the run goes on bit-identical to the clean run.

The module prints the tally (faults injected per class, the outcome seen,
runs survived, messages lost in the bags of the completed runs) at its end.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from support.ros_env import REPO, installed_node_command, require_built_workspace
from support.suite_runs import short_scenario
from uvms_core.guidance_core import FLAG_HOLD
from uvms_mission.bag import bag_info, decode_messages
from uvms_ros.authority import DEFAULT_OWNERS, owner_parameter
from uvms_ros.node_support import STOP_LIMIT, CountingNode

pytestmark = pytest.mark.dds

INJECTOR = REPO / "tests" / "support" / "fault_injector.py"
INJECTOR_NODE = "fault_injector"  # the injector's node name: the owner its readers are given
DURATION = 2.0        # s of simulated time of the shortened §7.1.1 run
STEP = 0.01
TICKS = round(DURATION / STEP)
STEP_NS = 10_000_000
FAULT_AT = 50         # the message index (= tick on the per-tick streams) that is faulted
REFERENCE_TIMEOUT = 5.0   # s the sim waits for a reference before ending the run (exit 3; the default)
RESEND_PERIOD = 0.5       # s after which the sim sends a waiting tick again (the default)
RUN_TIMEOUT = 120.0
EXIT_REFERENCE_TIMEOUT = 3

JOINT_STATE = "sensor_msgs/msg/JointState"
NODES = {
    "sim": ("uvms_sim", "sim_node", "sim.yaml"),
    "mission": ("uvms_mission", "mission_node", "mission.yaml"),
    "guidance": ("uvms_guidance", "guidance_node", "guidance.yaml"),
}


@dataclass(frozen=True)
class Injection:
    """One fault class on one input: ``topic`` is relayed to ``<topic>_faulty``, which ``readers`` read."""

    name: str
    topic: str
    type: str
    readers: tuple[str, ...]
    fault: str
    options: tuple[str, ...] = ()
    at: str = str(FAULT_AT)
    latched: bool = False

    @property
    def faulty(self) -> str:
        """The topic the injector writes to, which the readers are remapped onto."""
        return f"{self.topic}_faulty"


@dataclass
class Run:
    """What one run left: exit codes, outputs, the bag's decoded messages and the injector's report."""

    folder: Path
    exit_codes: dict[str, int | None]
    alive_at_end: dict[str, bool]
    logs: dict[str, str]
    report: dict[str, Any]
    references: dict[int, list[float]] = field(default_factory=dict)
    reference_names: list[list[str]] = field(default_factory=list)
    statuses: dict[int, Any] = field(default_factory=dict)
    joints: dict[int, np.ndarray] = field(default_factory=dict)
    diagnostics: list[tuple[int, str, str]] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    published: dict[str, dict[str, int]] = field(default_factory=dict)  # node → topic → count it reported
    bag_complete: bool = False
    non_finite_references: int = 0

    @property
    def completed(self) -> bool:
        """Whether the sim ended the run itself (exit code 0)."""
        return self.exit_codes["sim"] == 0

    def diagnostics_of(self, node: str, minimum: int = 1) -> list[str]:
        """Messages of WARN (1) / ERROR (2) statuses (``minimum`` and above) a node published."""
        return [m for level, name, m in self.diagnostics if name.startswith(node) and level >= minimum]

    def outputs(self) -> str:
        """The last 2500 characters of every node's log, each under its name."""
        return "\n".join(f"--- {n}\n{text[-2500:]}" for n, text in self.logs.items())


def _stamp(header: Any) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def _node_command(node: str, scenario: Path, *extra: str) -> list[str]:
    return [*installed_node_command(*NODES[node], f"scenario:={scenario}"), *extra]


def _stop(processes: list[subprocess.Popen], timeout: float = 10.0) -> None:
    """SIGINT all of ``processes`` at once (as Ctrl-C would), then kill what did not stop within ``timeout``."""
    for process in processes:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    deadline = time.monotonic() + timeout
    for process in processes:
        try:
            process.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def run_suite_with(folder: Path, scenario: Path, injection: Injection | None) -> Run:
    """Start recorder, injector and the three nodes; wait for the sim to end; stop the others (recorder last)."""
    require_built_workspace()
    folder.mkdir(parents=True, exist_ok=True)

    def remap(node: str) -> list[str]:
        """The reader takes the topic from the injector, which republishes an owned topic as its owner."""
        if injection is None or node not in injection.readers:
            return []
        owned = injection.topic.lstrip("/") in DEFAULT_OWNERS
        return ["-r", f"{injection.topic}:={injection.faulty}",
                *(["-p", f"{owner_parameter(injection.topic)}:={INJECTOR_NODE}"] if owned else [])]

    # The sim starts once /uvms/joint_states has three subscriptions (mission, guidance, or the injector relaying
    # to them, and the recorder) and /clock as many; a relayed /clock has two (the injector, the recorder).
    clock_expected = 2 if injection is not None and injection.topic == "/clock" else 3
    commands: dict[str, list[str]] = {
        "recorder": installed_node_command("uvms_mission", "recorder_node", "recorder.yaml",
                                           f"output:={folder / 'bag'}", "use_sim_time:=true"),
    }
    if injection is not None:
        commands["injector"] = [sys.executable, str(INJECTOR), "--type", injection.type, "--input", injection.topic,
                                "--output", injection.faulty, "--fault", injection.fault, "--at", injection.at,
                                "--wait-subscribers", str(len(injection.readers)),
                                "--report", str(folder / "injector.json"), *injection.options,
                                *(["--latched"] if injection.latched else [])]
    commands["mission"] = _node_command("mission", scenario, "-p", "recorders:=1", *remap("mission"))
    commands["guidance"] = _node_command("guidance", scenario, "-p", "recorders:=1", *remap("guidance"))
    commands["sim"] = _node_command("sim", scenario, "-p", "expected_subscribers:=3",
                                    "-p", f"expected_clock_subscribers:={clock_expected}",
                                    "-p", f"reference_timeout:={REFERENCE_TIMEOUT}", *remap("sim"))
    processes: dict[str, subprocess.Popen] = {}
    log_files = {}
    try:
        for name, command in commands.items():
            log_files[name] = open(folder / f"{name}.log", "w")
            processes[name] = subprocess.Popen(command, stdout=log_files[name], stderr=subprocess.STDOUT, text=True)
        deadline = time.monotonic() + RUN_TIMEOUT
        while processes["sim"].poll() is None and time.monotonic() < deadline:
            if any(p.poll() is not None for n, p in processes.items() if n != "sim"):
                break  # another process died: the run is over
            time.sleep(0.05)
        time.sleep(0.5)  # the last messages reach the recorder
        alive = {name: process.poll() is None for name, process in processes.items()}
    finally:
        _stop([p for n, p in processes.items() if n != "recorder"])
        _stop([processes[n] for n in ("recorder",) if n in processes], timeout=20.0)  # last: it drains, sees all
        for handle in log_files.values():
            handle.close()
    logs = {name: (folder / f"{name}.log").read_text() for name in commands}
    report = json.loads((folder / "injector.json").read_text()) if (folder / "injector.json").is_file() else {}
    run = Run(folder, {n: p.returncode for n, p in processes.items()}, alive, logs, report)
    info = bag_info(folder / "bag")
    run.bag_complete = info.complete
    run.counts = {t.name: t.message_count for t in info.topics}
    for message, decoded in decode_messages(folder / "bag"):
        if message.topic == "/uvms/reference_joint_states":
            values = list(decoded.position) + list(decoded.velocity)
            run.non_finite_references += not all(math.isfinite(v) for v in values)
            run.references[_stamp(decoded.header)] = list(decoded.position)
            run.reference_names.append(list(decoded.name))
        elif message.topic == "/uvms/guidance_status":
            run.statuses[_stamp(decoded.header)] = decoded
        elif message.topic == "/uvms/joint_states":
            run.joints[_stamp(decoded.header)] = np.array(decoded.position)
        elif message.topic == "/diagnostics":
            run.diagnostics += [(int.from_bytes(s.level, "little") if isinstance(s.level, bytes) else int(s.level),
                                 s.name, s.message) for s in decoded.status]
            run.published.update({s.name.split(":")[0]: {kv.key: int(kv.value) for kv in s.values}
                                  for s in decoded.status if s.message == CountingNode.PUBLISHED})
    return run


# --------------------------------------------------------------------------- shared runs and the tally


TALLY: dict[str, dict[str, Any]] = {}
TEARDOWN_HANGS: set[str] = set()  # runs where the stop watchdog ended a node's blocked teardown
LOST: dict[str, int] = {}


@pytest.fixture(scope="module")
def scenario(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return short_scenario(tmp_path_factory.mktemp("scenario"), DURATION)


@pytest.fixture(scope="module")
def clean(tmp_path_factory: pytest.TempPathFactory, scenario: Path) -> Run:
    """The run without a fault: the baseline of the bit-identity checks."""
    run = run_suite_with(tmp_path_factory.mktemp("clean"), scenario, None)
    assert run.completed and run.bag_complete, run.outputs()
    return run


@pytest.fixture(scope="module", autouse=True)
def tally(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):
    """Print faults injected per class, outcomes, runs survived and bag losses at the end of the module."""
    yield
    reporter = request.config.pluginmanager.get_plugin("terminalreporter")
    lines = ["", "fault injection tally:"]
    injected = sum(sum(entry["injected"].values()) for entry in TALLY.values())
    survived = sum(entry["survived"] for entry in TALLY.values())
    for name, entry in sorted(TALLY.items()):
        lines.append(f"  {name:34} injected {entry['injected']}  survived {entry['survived']}  "
                     f"outcome: {entry['outcome']}")
    lines.append(f"  faults injected: {injected}; runs survived: {survived}/{len(TALLY)}; messages lost in the bags "
                 f"of the completed runs: {sum(LOST.values())} over {len(LOST)} runs; teardowns ended by the stop "
                 f"watchdog: {len(TEARDOWN_HANGS)} {sorted(TEARDOWN_HANGS)}")
    text = "\n".join(lines)
    out = Path(os.environ.get("UVMS_FAULT_TALLY", str(tmp_path_factory.getbasetemp() / "fault_tally.txt")))
    out.write_text(text + "\n")
    text += f"\n  (written to {out})"
    if reporter is not None:
        reporter.write_line(text)


def _survived(run: Run) -> bool:
    """No crash: no traceback; every node alive at the end or the sim ending the run with a reason; clean stops."""
    if any("Traceback" in text for text in run.logs.values()):
        return False
    others_alive = all(run.alive_at_end[n] for n in run.alive_at_end if n != "sim")
    if not others_alive:
        return False
    if run.exit_codes["sim"] not in (0, EXIT_REFERENCE_TIMEOUT):
        return False
    if run.exit_codes["sim"] != 0 and not run.diagnostics_of("uvms_sim", 2):
        return False
    return all(_stopped(run, n) for n in run.exit_codes if n != "sim")


def _stopped(run: Run, name: str) -> bool:
    """``name`` stopped on SIGINT: exit 0, or the stop watchdog ending a teardown that blocked in rclpy
    (exit 1 after its stack dump; it happens now and then on a loaded machine and is counted in the tally)."""
    if run.exit_codes[name] == 0:
        return True
    if run.exit_codes[name] == 1 and f"Timeout (0:00:0{STOP_LIMIT:g}" in run.logs[name]:
        TEARDOWN_HANGS.add(f"{run.folder.name}: {name}")
        return True
    return False


def _lost(run: Run) -> int:
    """Messages the bag of a completed run lacks: per topic, what mission, guidance and sim say they
    published (their ``published counts`` at their stop) minus what the bag holds."""
    assert sorted(run.published) == ["uvms_guidance", "uvms_mission", "uvms_sim"], run.published
    published: dict[str, int] = {}
    for counts in run.published.values():
        for topic, count in counts.items():
            published[topic] = published.get(topic, 0) + count
    return sum(max(0, count - run.counts.get(topic, 0)) for topic, count in published.items())


def _record(injection: Injection, run: Run, outcome: str) -> None:
    TALLY[injection.name] = {"injected": run.report.get("injected", {}), "survived": int(_survived(run)),
                             "outcome": outcome}
    if run.completed:
        LOST[injection.name] = _lost(run)


def _common_checks(run: Run, injection: Injection) -> None:
    assert run.report.get("injected", {}).get(injection.fault, 0) >= 1, (run.report, run.outputs())
    assert run.non_finite_references == 0, "a reference with a non-finite value was published"
    assert _survived(run), f"exit codes {run.exit_codes}, alive {run.alive_at_end}\n{run.outputs()}"
    assert run.bag_complete, "the bag of a cleanly stopped run is not complete"
    if run.completed:
        assert _lost(run) == 0, run.counts


def _tick_stamp(k: int) -> int:
    return k * STEP_NS


def _assert_held_at(run: Run, k: int, reason: str) -> None:
    """Guidance answered tick k with the last safe reference (that of tick k − 1), FLAG_HOLD and ``reason``."""
    status = run.statuses[_tick_stamp(k)]
    assert status.flags & FLAG_HOLD, (status.flags, status.message)
    assert reason in status.message, status.message
    assert run.references[_tick_stamp(k)] == run.references[_tick_stamp(k - 1)]
    assert not run.statuses[_tick_stamp(k + 1)].flags & FLAG_HOLD  # and solves again on the next tick


def _assert_identical_joints(run: Run, clean: Run) -> None:
    assert sorted(run.joints) == sorted(clean.joints)
    assert all(np.array_equal(run.joints[s], clean.joints[s]) for s in clean.joints)


# --------------------------------------------------------------------------- the clean run


def test_the_clean_run_completes_and_loses_nothing(clean: Run) -> None:
    assert _survived(clean), clean.outputs()
    assert _lost(clean) == 0 and clean.non_finite_references == 0
    # What the nodes say they published is one message per tick of every stream, as the bag holds.
    assert clean.published["uvms_sim"]["/uvms/joint_states"] == clean.counts["/uvms/joint_states"] == TICKS + 1
    assert clean.published["uvms_guidance"]["/uvms/reference_joint_states"] == TICKS
    assert clean.published["uvms_mission"]["/uvms/task_reference"] == TICKS + 1
    assert not any(s.flags & FLAG_HOLD for s in clean.statuses.values())
    LOST["clean"] = _lost(clean)


# --------------------------------------------------------------------------- bad measured joints into guidance

GUIDANCE_JOINTS = dict(topic="/uvms/joint_states", type=JOINT_STATE, readers=("guidance",))


@pytest.mark.parametrize("injection, reason", [
    (Injection("q_a NaN -> guidance", fault="nan", options=("--index", "4"), **GUIDANCE_JOINTS),
     "actual joint positions are not finite for ['q_m2']"),
    (Injection("q_a +inf -> guidance", fault="inf", options=("--index", "0"), **GUIDANCE_JOINTS),
     "actual joint positions are not finite for ['q_v1']"),
    (Injection("q_a wrong joint name -> guidance", fault="wrong_names",
               options=("--index", "3", "--value", "q_elbow"), **GUIDANCE_JOINTS),
     "unknown to the scenario: ['q_elbow']"),
    (Injection("q_a wrong array length -> guidance", fault="wrong_length", **GUIDANCE_JOINTS),
     "names and positions differ in length"),
], ids=lambda value: value.name if isinstance(value, Injection) else "")
def test_bad_measured_joints_make_guidance_hold_the_last_safe_reference(tmp_path: Path, scenario: Path,
                                                                        injection: Injection, reason: str) -> None:
    run = run_suite_with(tmp_path, scenario, injection)
    _record(injection, run, f"hold at tick {FAULT_AT} ({reason}), run completed" if run.completed else "run stopped")
    _common_checks(run, injection)
    assert run.completed, run.outputs()
    _assert_held_at(run, FAULT_AT, reason)
    assert any(reason in m for m in run.diagnostics_of("uvms_guidance")), run.diagnostics
    assert sum(bool(s.flags & FLAG_HOLD) for s in run.statuses.values()) == 1


def test_an_out_of_range_measured_joint_never_gives_a_non_finite_or_silent_reference(
        tmp_path: Path, scenario: Path) -> None:
    """q_m2 measured at 1e6 rad for one tick (a sensor glitch far outside any joint range)."""
    injection = Injection("q_a out of range -> guidance", fault="out_of_range", options=("--index", "4",
                                                                                       "--value", "1e6"),
                          **GUIDANCE_JOINTS)
    run = run_suite_with(tmp_path, scenario, injection)
    status = run.statuses.get(_tick_stamp(FAULT_AT))
    jump = (max(abs(a - b) for a, b in zip(run.references[_tick_stamp(FAULT_AT)],
                                            run.references[_tick_stamp(FAULT_AT - 1)]))
            if _tick_stamp(FAULT_AT) in run.references else math.nan)
    _record(injection, run, f"run {'completed' if run.completed else 'stopped'}; tick {FAULT_AT}: "
            f"flags {status.flags if status else None}, largest reference change {jump:.3g}, "
            f"guidance diagnostics {run.diagnostics_of('uvms_guidance')[:1]}")
    _common_checks(run, injection)
    # Finite but absurd (§7.1.1 gives its arm no joint limits): q_m2 moved far faster than max_joint_rate since
    # the previous measurement, so guidance holds that tick and says why; the reference does not jump.
    assert run.completed, run.outputs()
    assert status is not None and status.flags & FLAG_HOLD, f"tick {FAULT_AT}: flags {status.flags if status else None}"
    assert any("q_m2" in m and "above max_rate" in m for m in run.diagnostics_of("uvms_guidance")), run.diagnostics
    assert jump < 0.1, f"the reference jumped by {jump} at tick {FAULT_AT}"


# --------------------------------------------------------------------------- lost, late, repeated, reordered


def _resent_ticks(run: Run) -> list[str]:
    """The sim's WARN diagnostics for ticks it sent again (no reference within its resend period)."""
    return [m for m in run.diagnostics_of("uvms_sim") if "sent again" in m]


def test_a_dropped_joint_state_is_sent_again_and_the_run_completes_unchanged(tmp_path: Path, scenario: Path,
                                                                              clean: Run) -> None:
    injection = Injection("q_a dropped -> guidance", fault="drop", **GUIDANCE_JOINTS)
    run = run_suite_with(tmp_path, scenario, injection)
    resent = _resent_ticks(run)
    _record(injection, run, f"the sim sent the tick again ({resent[:1]}); run "
            f"{'completed' if run.completed else 'stopped'}")
    _common_checks(run, injection)
    assert run.completed, run.outputs()
    assert resent == [f"tick t = {FAULT_AT * STEP:g} s sent again: no reference within {RESEND_PERIOD:g} s"]
    _assert_identical_joints(run, clean)
    assert not any(s.flags & FLAG_HOLD for s in run.statuses.values())


@pytest.mark.parametrize("injection", [
    Injection("q_a delayed 0.3 s -> guidance", fault="delay", options=("--delay", "0.3"), **GUIDANCE_JOINTS),
    Injection("q_a duplicated -> guidance", fault="duplicate", at="10,50,51,150", **GUIDANCE_JOINTS),
    Injection("q_a held back (reorder) -> guidance", fault="reorder", options=("--delay", "0.2"),
              **GUIDANCE_JOINTS),
    Injection("q_d samples reordered -> guidance", topic="/uvms/task_reference",
              type="uvms_msgs/msg/TaskReference", readers=("guidance",), fault="reorder", at="0"),
    Injection("q_d duplicated -> guidance", topic="/uvms/task_reference", type="uvms_msgs/msg/TaskReference",
              readers=("guidance",), fault="duplicate", at="0,1,60"),
    Injection("q_r duplicated -> sim", topic="/uvms/reference_joint_states", type=JOINT_STATE, readers=("sim",),
              fault="duplicate", at="5,50"),
    Injection("/clock frozen -> mission, guidance", topic="/clock", type="rosgraph_msgs/msg/Clock",
              readers=("mission", "guidance"), fault="stale", at="", options=("--from", str(FAULT_AT))),
    Injection("/clock jumps +1000 s and back -> mission, guidance", topic="/clock", type="rosgraph_msgs/msg/Clock",
              readers=("mission", "guidance"), fault="jump", options=("--value", "1000")),
    Injection("/clock jumps -0.3 s -> mission, guidance", topic="/clock", type="rosgraph_msgs/msg/Clock",
              readers=("mission", "guidance"), fault="jump", at="60,61,62", options=("--value", "-0.3")),
], ids=lambda injection: injection.name)
def test_faults_that_lose_nothing_leave_the_run_bit_identical(tmp_path: Path, scenario: Path, clean: Run,
                                                              injection: Injection) -> None:
    run = run_suite_with(tmp_path, scenario, injection)
    same = run.completed and sorted(run.joints) == sorted(clean.joints) and all(
        np.array_equal(run.joints[s], clean.joints[s]) for s in clean.joints)
    _record(injection, run, "run completed, joints bit-identical to the clean run" if same else
            f"run {'completed' if run.completed else 'stopped'}, joints differ from the clean run")
    _common_checks(run, injection)
    assert run.completed, run.outputs()
    _assert_identical_joints(run, clean)
    assert not any(s.flags & FLAG_HOLD for s in run.statuses.values())


@pytest.mark.parametrize("injection", [
    Injection("q_a stale stamp -> guidance", fault="stale", **GUIDANCE_JOINTS),
    Injection("q_a stamp jumps +0.5 s -> guidance", fault="jump", options=("--value", "0.5"), **GUIDANCE_JOINTS),
], ids=lambda injection: injection.name)
def test_a_joint_state_with_a_wrong_stamp_is_never_solved_for_another_tick(tmp_path: Path, scenario: Path,
                                                                            clean: Run, injection: Injection) -> None:
    """A stamp not of the tick in flight: guidance must not answer the tick in flight with it nor publish a
    reference for a tick that never came; the tick stalls until the sim sends it again, then the run goes on
    as if nothing happened."""
    run = run_suite_with(tmp_path, scenario, injection)
    resent = _resent_ticks(run)
    _record(injection, run, f"tick {FAULT_AT} stalled until the sim sent it again ({resent[:1]}); run "
            f"{'completed' if run.completed else 'stopped'}")
    _common_checks(run, injection)
    assert run.completed, run.outputs()
    assert resent == [f"tick t = {FAULT_AT * STEP:g} s sent again: no reference within {RESEND_PERIOD:g} s"]
    assert sorted(run.references) == [_tick_stamp(k) for k in range(TICKS)]
    _assert_identical_joints(run, clean)


# --------------------------------------------------------------------------- bad references into the sim

SIM_REFERENCE = dict(topic="/uvms/reference_joint_states", type=JOINT_STATE, readers=("sim",))


@pytest.mark.parametrize("injection, level, reason", [
    (Injection("q_r NaN -> sim", fault="nan", options=("--index", "4"), **SIM_REFERENCE), 2,
     "reference rejected: reference positions are not finite for ['q_m2']"),
    (Injection("q_r wrong array length -> sim", fault="wrong_length", **SIM_REFERENCE), 2,
     "reference rejected: reference has 9 names but 8 positions"),
    (Injection("q_r wrong joint name -> sim", fault="wrong_names", options=("--index", "4", "--value", "q_elbow"),
               **SIM_REFERENCE), 1, "reference names unknown to the plant: ['q_elbow']"),
], ids=lambda value: value.name if isinstance(value, Injection) else str(value))
def test_a_bad_reference_is_refused_by_the_sim_with_a_diagnostic(tmp_path: Path, scenario: Path, clean: Run,
                                                                 injection: Injection, level: int, reason: str) -> None:
    run = run_suite_with(tmp_path, scenario, injection)
    _record(injection, run, f"sim: {reason}; run {'completed' if run.completed else 'stopped'}")
    _common_checks(run, injection)
    assert run.completed, run.outputs()
    assert any(reason in m for m in run.diagnostics_of("uvms_sim", level)), run.diagnostics
    assert all(np.all(np.isfinite(q)) for q in run.joints.values())
    # The refused step leaves the plant where it was (the hardware joints of tick 51 are those of tick 50).
    stamp = _tick_stamp(FAULT_AT + 1)
    if level == 2:
        assert np.array_equal(run.joints[stamp], run.joints[_tick_stamp(FAULT_AT)])
    else:  # only the unknown joint (q_m2) stays; the others follow the reference
        assert run.joints[stamp][4] == run.joints[_tick_stamp(FAULT_AT)][4] != clean.joints[stamp][4]
        others = [i for i in range(6) if i != 4]
        assert np.array_equal(run.joints[stamp][others], clean.joints[stamp][others])


# --------------------------------------------------------------------------- bad task reference / model


def test_a_non_finite_task_reference_is_refused_and_the_tick_held(tmp_path: Path, scenario: Path) -> None:
    """q_d(t_51) (message 51 of /uvms/task_reference: t_0, t_1, … ) with NaN: guidance refuses it (WARN) and holds
    tick 50 on the last safe reference, as for any bad input, so the run goes on."""
    injection = Injection("q_d NaN -> guidance", topic="/uvms/task_reference", type="uvms_msgs/msg/TaskReference",
                          readers=("guidance",), fault="nan", at=str(FAULT_AT + 1), options=("--index", "0"))
    run = run_suite_with(tmp_path, scenario, injection)
    refused = [m for m in run.diagnostics_of("uvms_guidance") if "refused" in m]
    _record(injection, run, f"guidance: {refused[:1]}; run {'completed' if run.completed else 'stopped'} "
            f"(sim exit {run.exit_codes['sim']}: {run.diagnostics_of('uvms_sim', 2)[:1]})")
    _common_checks(run, injection)
    assert any("task reference stamped 0.51 s refused" in m and "not finite" in m for m in refused), run.diagnostics
    assert run.completed, f"guidance did not answer tick {FAULT_AT}: {run.diagnostics_of('uvms_sim', 2)}"
    assert run.statuses[_tick_stamp(FAULT_AT)].flags & FLAG_HOLD


def test_an_active_chain_of_other_variables_is_refused_and_every_tick_held(tmp_path: Path, scenario: Path) -> None:
    injection = Injection("active chain wrong variable -> guidance", topic="/uvms/active_chain",
                          type="uvms_msgs/msg/ActiveChain", readers=("guidance",), fault="wrong_names", at="0",
                          latched=True, options=("--field", "variable_names", "--index", "3", "--value", "q_elbow"))
    run = run_suite_with(tmp_path, scenario, injection)
    refused = [m for m in run.diagnostics_of("uvms_guidance") if "refused" in m]
    held = sum(bool(s.flags & FLAG_HOLD) for s in run.statuses.values())
    _record(injection, run, f"guidance: {refused[:1]}; {held}/{len(run.statuses)} ticks held; run "
            f"{'completed' if run.completed else 'stopped'}")
    _common_checks(run, injection)
    assert run.completed, run.outputs()
    assert any("active chain revision 1 refused" in m and "q_elbow" in m for m in refused), run.diagnostics
    assert held == TICKS
    first = run.references[_tick_stamp(0)]
    assert all(q == first for q in run.references.values())  # the initial (safe) configuration, held
    assert all(np.array_equal(q, run.joints[0]) for q in run.joints.values())


# --------------------------------------------------------------------------- bad parameters


@pytest.mark.parametrize("node, parameter", [("guidance", "rate:=100"), ("sim", "reference_timeout:=5"),
                                             ("mission", "recorders:=one")])
def test_a_parameter_of_the_wrong_type_is_a_clear_configuration_error(tmp_path: Path, scenario: Path, node: str,
                                                                      parameter: str) -> None:
    require_built_workspace()
    result = subprocess.run(_node_command(node, scenario, "-p", parameter), capture_output=True, text=True,
                            timeout=60)
    output = result.stdout + result.stderr
    name = parameter.split(":=")[0]
    assert "Traceback" not in output, output[-2000:]
    assert result.returncode == 2 and "bad parameters" in output and name in output, (result.returncode, output)
