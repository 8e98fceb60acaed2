"""Two hosts over DDS: the sim on a "vehicle computer", mission, guidance and the recorder on a "topside computer".

Each computer is a Linux network namespace (``ip netns``, needs root) joined by
a veth pair with a private /30 (10.231.0.1 vehicle, 10.231.0.2 topside): the
namespaces share no network with each other or the host except that link.
Discovery is unicast only, as a deployment on a tether would configure it:
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (no multicast; nodes on the same
computer find each other over its loopback) and ``ROS_STATIC_PEERS`` naming the
other computer's address; shared memory is off (``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``)
so every message crosses the link as UDP. The §7.1.1 scenario then runs in
lockstep to completion, and the recorded joints must match the library-only
result (the same-host DDS run matches it to 1e-9 too, ``test_suite_over_dds``),
with one message per tick on every stream and the traffic seen on the link.
A control run with the static peers left out must not start (the sim's start
timeout), which shows that nothing reaches the other namespace another way.

The namespaces are removed by a finalizer, even when the test fails. Without
root or ``ip netns`` the test fails saying so; it never skips.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from support.ros_env import installed_node_command, require_built_workspace
from support.suite_runs import JOINTS, SCENARIO, TICKS, library_only
from uvms_mission.bag import bag_info, decode_messages

pytestmark = pytest.mark.dds

VEHICLE_ADDRESS, TOPSIDE_ADDRESS = "10.231.0.1", "10.231.0.2"
PREFIX = 30
RUN_TIMEOUT = 240.0


def _ip(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["ip", *args], capture_output=True, text=True)


def _checked(*args: str) -> None:
    result = _ip(*args)
    if result.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {result.stderr.strip()}")


class Hosts:
    """Two network namespaces joined by a veth pair; ``remove`` deletes both (and so the pair)."""

    def __init__(self) -> None:
        tag = os.getpid() % 100_000
        self.vehicle, self.topside = f"uvms-vehicle-{tag}", f"uvms-topside-{tag}"
        self.vehicle_link, self.topside_link = f"uvv{tag}", f"uvt{tag}"
        self.created: list[str] = []

    def create(self) -> None:
        """Add both namespaces and the veth pair between them, address each end and bring the links up."""
        for namespace in (self.vehicle, self.topside):
            _checked("netns", "add", namespace)
            self.created.append(namespace)
        _checked("link", "add", self.vehicle_link, "type", "veth", "peer", "name", self.topside_link)
        for namespace, link, address in ((self.vehicle, self.vehicle_link, VEHICLE_ADDRESS),
                                         (self.topside, self.topside_link, TOPSIDE_ADDRESS)):
            _checked("link", "set", link, "netns", namespace)
            _checked("-n", namespace, "addr", "add", f"{address}/{PREFIX}", "dev", link)
            _checked("-n", namespace, "link", "set", "lo", "up")
            _checked("-n", namespace, "link", "set", link, "up")

    def link_bytes(self) -> int:
        """Bytes received + sent on the vehicle end of the link so far."""
        out = _ip("-n", self.vehicle, "-s", "-j", "link", "show", self.vehicle_link)
        stats = json.loads(out.stdout)[0]["stats64"]
        return int(stats["rx"]["bytes"]) + int(stats["tx"]["bytes"])

    def remove(self) -> None:
        """Delete the veth pair if it is still in the host namespace, then the namespaces created."""
        if _ip("link", "show", self.vehicle_link).returncode == 0:  # still in the host namespace
            _ip("link", "del", self.vehicle_link)
        for namespace in self.created:
            _ip("netns", "del", namespace)
        self.created.clear()


@pytest.fixture(scope="module")
def hosts(request: pytest.FixtureRequest) -> Hosts:
    require_built_workspace()
    if os.geteuid() != 0:
        pytest.fail("network namespaces need root: run this test as root (it creates 'ip netns' and a veth pair)")
    if shutil.which("ip") is None:
        pytest.fail("the 'ip' command (iproute2) is not installed: network namespaces are unavailable")
    created = Hosts()
    request.addfinalizer(created.remove)
    try:
        created.create()
    except RuntimeError as error:
        pytest.fail(f"cannot create the network namespaces for the two hosts: {error}")
    return created


def _environment(peer: str | None) -> dict[str, str]:
    """The suite's environment for one computer: unicast discovery of ``peer``, UDP only."""
    env = dict(os.environ)
    env.update({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"})
    env.pop("ROS_STATIC_PEERS", None)
    if peer is not None:
        env["ROS_STATIC_PEERS"] = peer
    return env


def _start(namespace: str, command: list[str], env: dict[str, str], log: Path) -> subprocess.Popen:
    handle = open(log, "w")
    try:
        return subprocess.Popen(["ip", "netns", "exec", namespace, *command], env=env, stdout=handle,
                                stderr=subprocess.STDOUT, text=True)
    finally:
        handle.close()  # the child holds its own copy


def _stop(processes: dict[str, subprocess.Popen]) -> None:
    for process in processes.values():
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    for process in processes.values():
        try:
            process.wait(15)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


@dataclass
class TwoHostRun:
    """What one two-host run left: exit codes, the nodes alive at the end, logs, link traffic, duration."""

    codes: dict[str, int]        # exit codes (after SIGINT for the nodes still running at the end)
    alive_at_end: set[str]       # nodes still running when the sim ended the run
    logs: dict[str, str]
    link_bytes: int              # bytes through the veth link during the run
    wall: float                  # s, start to stop

    def outputs(self) -> str:
        """The last 2000 characters of every node's log, each under its name."""
        return "\n".join(f"--- {n}\n{t[-2000:]}" for n, t in self.logs.items())


def run_two_hosts(hosts: Hosts, folder: Path, static_peers: bool, start_timeout: float = 30.0) -> TwoHostRun:
    """Sim on the vehicle computer; recorder, mission and guidance on the topside computer."""
    folder.mkdir(parents=True, exist_ok=True)
    vehicle_env = _environment(TOPSIDE_ADDRESS if static_peers else None)
    topside_env = _environment(VEHICLE_ADDRESS if static_peers else None)
    scenario = f"scenario:={SCENARIO}"
    before, started = hosts.link_bytes(), time.monotonic()
    processes = {
        "recorder": _start(hosts.topside, installed_node_command("uvms_mission", "recorder_node", "recorder.yaml",
                                                f"output:={folder / 'bag'}", "use_sim_time:=true"),
                           topside_env, folder / "recorder.log"),
    }
    processes["mission"] = _start(hosts.topside, installed_node_command("uvms_mission", "mission_node", "mission.yaml",
                                                                        scenario, "recorders:=1"),
                                  topside_env, folder / "mission.log")
    processes["guidance"] = _start(hosts.topside, installed_node_command("uvms_guidance", "guidance_node",
                                                                         "guidance.yaml", scenario, "recorders:=1"),
                                   topside_env, folder / "guidance.log")
    processes["sim"] = _start(hosts.vehicle, installed_node_command("uvms_sim", "sim_node", "sim.yaml", scenario,
                                                   "expected_subscribers:=3", f"start_timeout:={start_timeout}"),
                              vehicle_env, folder / "sim.log")
    try:
        deadline = time.monotonic() + RUN_TIMEOUT
        while processes["sim"].poll() is None and time.monotonic() < deadline:
            if any(p.poll() is not None for n, p in processes.items() if n != "sim"):
                break
            time.sleep(0.1)
        time.sleep(0.5)  # the last messages reach the recorder
        codes_at_end = {name: process.poll() for name, process in processes.items()}
    finally:
        _stop({n: processes[n] for n in ("sim", "mission", "guidance")})
        _stop({"recorder": processes["recorder"]})
    return TwoHostRun({name: process.returncode for name, process in processes.items()},
                      {name for name, code in codes_at_end.items() if code is None},
                      {name: (folder / f"{name}.log").read_text() for name in processes},
                      hosts.link_bytes() - before, time.monotonic() - started)


def test_the_scenario_runs_across_two_hosts_with_static_peers(hosts: Hosts, tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    run = run_two_hosts(hosts, tmp_path, static_peers=True)
    assert run.codes["sim"] == 0, f"exit codes {run.codes}\n{run.outputs()}"
    assert run.alive_at_end == {"recorder", "mission", "guidance"}, run.outputs()
    assert all(code == 0 for code in run.codes.values()), run.codes  # and they stop cleanly on SIGINT
    assert not any("Traceback" in t for t in run.logs.values()), run.outputs()
    info = bag_info(tmp_path / "bag")
    assert info.complete
    counts = {t.name: t.message_count for t in info.topics}
    for topic, count in {"/clock": TICKS + 1, "/uvms/joint_states": TICKS + 1, "/uvms/task_reference": TICKS + 1,
                         "/uvms/reference_joint_states": TICKS, "/uvms/guidance_status": TICKS}.items():
        assert counts[topic] == count, (topic, counts)
    recorded, factor, stepping = {}, None, None
    for message, decoded in decode_messages(tmp_path / "bag"):
        if message.topic == "/uvms/joint_states":
            assert list(decoded.name) == JOINTS
            recorded[decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec] = np.array(decoded.position)
        elif message.topic == "/diagnostics":
            for status in decoded.status:
                values = {kv.key: kv.value for kv in status.values}
                if "real_time_factor" in values:
                    factor, stepping = float(values["real_time_factor"]), float(values["wall_time"])
    expected = library_only()
    assert sorted(recorded) == sorted(expected)
    worst = max(float(np.max(np.abs(recorded[s] - expected[s]))) for s in expected)
    assert worst <= 1e-9, worst
    # Every tick crossed the link: q_a to topside and q_r back, at least (the data, then acknowledgements).
    assert run.link_bytes > TICKS * 2 * 100, run.link_bytes
    with capsys.disabled():
        print(f"\nmultihost: {TICKS} ticks, stepping {stepping:.3f} s (real-time factor {factor:.2f}), "
              f"{run.wall:.1f} s in all; {run.link_bytes / 1e6:.2f} MB on the link; "
              f"max |q - library| = {worst:.3g}")


def test_without_static_peers_the_hosts_do_not_discover_each_other(hosts: Hosts, tmp_path: Path) -> None:
    """The control: LOCALHOST discovery alone cannot cross the link, so the sim never starts (exit 4)."""
    run = run_two_hosts(hosts, tmp_path, static_peers=False, start_timeout=6.0)
    assert run.codes["sim"] == 4, f"exit codes {run.codes}\n{run.outputs()}"
    assert "lockstep could not start within 6.0 s: 0/3 subscribers" in run.logs["sim"], run.outputs()
    assert run.alive_at_end == {"recorder", "mission", "guidance"}  # topside waits, unharmed
