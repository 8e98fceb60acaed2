"""The live Foxglove server over DDS: a WebSocket client sees the suite's channels and decodes their messages."""

from __future__ import annotations

import asyncio
import json
import re
import signal
import struct
import subprocess
import threading
from typing import Any

import pytest

from support.ros_env import installed_node_command, require_built_workspace, start

pytestmark = pytest.mark.dds

SUBPROTOCOL = "foxglove.sdk.v1"   # what the server of the foxglove-sdk package speaks
MESSAGE_DATA = 0x01   # binary opcode of a message on a subscribed channel
SERVING = re.compile(r"Foxglove WebSocket server on ws://127\.0\.0\.1:(\d+)")


@pytest.fixture(autouse=True)
def built_workspace() -> None:
    require_built_workspace()


class Output:
    """The output of a process, read in a thread, and the port its server logs."""

    def __init__(self, process: subprocess.Popen[str]) -> None:
        self.lines: list[str] = []
        self._port: int | None = None
        self._logged = threading.Event()
        self._reader = threading.Thread(target=self._read, args=(process,), daemon=True)
        self._reader.start()

    def _read(self, process: subprocess.Popen[str]) -> None:
        assert process.stdout is not None
        for line in process.stdout:
            self.lines.append(line)
            found = SERVING.search(line)
            if found:
                self._port = int(found.group(1))
                self._logged.set()
        self._logged.set()

    def port(self, timeout: float = 60.0) -> int:
        """The port the server logged (waiting up to ``timeout`` s for it)."""
        self._logged.wait(timeout)
        assert self._port is not None, "the live server did not serve:\n" + self.text()
        return self._port

    def text(self, timeout: float = 15.0) -> str:
        """Everything the process printed, once it ended (within ``timeout`` s)."""
        self._reader.join(timeout)
        return "".join(self.lines)


async def _client(port: int, wanted: tuple[str, ...], timeout: float) -> tuple[dict[str, Any], dict[str, bytes]]:
    """Connect, read the advertised channels, subscribe to ``wanted`` and return (channels by topic, the first
    message payload of each wanted topic)."""
    import websockets

    channels: dict[str, Any] = {}
    payloads: dict[str, bytes] = {}
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL]) as socket:
        async def read() -> None:
            subscribed: dict[int, str] = {}
            async for frame in socket:
                if isinstance(frame, str):
                    message = json.loads(frame)
                    if message["op"] == "advertise":
                        for channel in message["channels"]:
                            channels[channel["topic"]] = channel
                        new = [c for c in message["channels"] if c["topic"] in wanted]
                        for channel in new:
                            subscribed[channel["id"]] = channel["topic"]
                        if new:
                            await socket.send(json.dumps({"op": "subscribe", "subscriptions": [
                                {"id": c["id"], "channelId": c["id"]} for c in new]}))
                elif frame[0] == MESSAGE_DATA:
                    (subscription,) = struct.unpack_from("<I", frame, 1)
                    payloads.setdefault(subscribed[subscription], bytes(frame[13:]))
                    if set(payloads) == set(wanted):
                        return
        await asyncio.wait_for(read(), timeout)
    return channels, payloads


def test_a_client_sees_the_suite_channels_and_decodes_a_stream_and_a_latched_message() -> None:
    import rclpy
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from uvms_ros import topics

    process = start(installed_node_command("uvms_mission", "live_server_node", "live_server.yaml", "port:=0"))
    output = Output(process)
    rclpy.init()
    node = rclpy.create_node("live_server_probe")
    try:
        port = output.port()
        joints = node.create_publisher(JointState, topics.JOINT_STATES, topics.stream_qos())
        description = node.create_publisher(String, topics.ROBOT_DESCRIPTION, topics.latched_qos())
        description.publish(String(data="<robot name='probe'/>"))  # before any client: latched, sent on subscribe
        sent = JointState(name=["q_m1", "q_m2"], position=[0.25, -1.5])
        sent.header.stamp.sec = 7
        stop = threading.Event()

        def publish() -> None:
            while not stop.wait(0.05):
                joints.publish(sent)

        publisher = threading.Thread(target=publish, daemon=True)
        publisher.start()
        try:
            channels, payloads = asyncio.run(_client(port, ("/uvms/joint_states", "/robot_description"), 30.0))
        finally:
            stop.set()
            publisher.join()
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        process.send_signal(signal.SIGINT)
        process.wait(timeout=15)
    assert {"/uvms/joint_states", "/uvms/scene_markers", "/uvms/active_chain", "/robot_description",
            "/diagnostics"} <= set(channels), sorted(channels)
    state = channels["/uvms/joint_states"]
    assert (state["encoding"], state["schemaName"], state["schemaEncoding"]) == ("cdr", "sensor_msgs/msg/JointState",
                                                                               "ros2msg")
    assert "MSG: std_msgs/Header" in state["schema"]
    received = deserialize_message(payloads["/uvms/joint_states"], JointState)
    assert list(received.name) == list(sent.name) and list(received.position) == list(sent.position)
    assert received.header.stamp.sec == 7
    assert deserialize_message(payloads["/robot_description"], String).data == "<robot name='probe'/>"
    assert "Traceback" not in output.text()


def test_a_port_in_use_is_one_fatal_line_naming_it() -> None:
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        process = start(installed_node_command("uvms_mission", "live_server_node", "live_server.yaml",
                                               f"port:={port}"))
        output, _ = process.communicate(timeout=60)
    assert process.returncode == 2, output
    assert f"bad parameters: cannot serve on 127.0.0.1:{port}: " in output and "Address already in use" in output
    assert "Traceback" not in output
