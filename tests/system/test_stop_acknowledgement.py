"""A stopping node waits for its readers' acknowledgements, and its DDS profile is the suite's."""

from __future__ import annotations

import os
import signal
import time
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

from support.ros_env import INSTALL, python_command, require_built_workspace, start, wait_until
from uvms_ros import node_support

TOPIC = "/test/acknowledged_numbers"
COUNT = 200

# A node of the suite's kind that, once matched and told to go, publishes COUNT numbers and ends its run.
PUBLISHER = f"""
import sys
from pathlib import Path
from std_msgs.msg import Int32
from uvms_ros import topics
from uvms_ros.node_support import CountingNode, run_node

markers = Path(sys.argv[1])

class Numbers(CountingNode):
    def __init__(self):
        super().__init__("numbers", "test")
        self._publisher = self.create_publisher(Int32, "{TOPIC}", topics.stream_qos())
        self.create_timer(0.01, self._poll)

    def _poll(self):
        if self._publisher.get_subscription_count() > 0:
            (markers / "matched").touch()
        if (markers / "go").exists() and self.exit_code is None:
            for k in range({COUNT}):
                self._publisher.publish(Int32(data=k))
            self.exit_code = 0
            (markers / "ended").touch()

run_node(Numbers, "numbers", ())
"""

# A plain subscriber that prints how many numbers it took when it is interrupted.
SUBSCRIBER = f"""
import rclpy
from rclpy.qos import HistoryPolicy
from std_msgs.msg import Int32
from uvms_ros import topics

rclpy.init()
node = rclpy.create_node("counter")
qos = topics.live_stream_qos()
qos.history = HistoryPolicy.KEEP_ALL
taken = []
node.create_subscription(Int32, "{TOPIC}", lambda message: taken.append(message.data), qos)
print("subscribed", flush=True)
try:
    rclpy.spin(node)
except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
    pass
print("taken", len(taken), taken == list(range(len(taken))), flush=True)
"""


@pytest.mark.dds
def test_a_node_stops_only_once_a_reader_that_was_frozen_took_everything(tmp_path: Path) -> None:
    """The reader is frozen (SIGSTOP) while the node publishes and ends its run, and thawed just
    after: the node, still waiting for its acknowledgement, outlives the thaw and the reader takes
    all COUNT numbers. A node that exited at once would take its unsent samples with it."""
    require_built_workspace()
    subscriber = start(python_command("-c", SUBSCRIBER))
    publisher = None
    try:
        assert subscriber.stdout is not None and subscriber.stdout.readline().strip() == "subscribed"
        publisher = start(python_command("-c", PUBLISHER, str(tmp_path)))
        assert wait_until(lambda: (tmp_path / "matched").exists(), 30.0), "the publisher never matched"
        time.sleep(0.5)  # the reader's side of the match too
        subscriber.send_signal(signal.SIGSTOP)
        (tmp_path / "go").touch()
        assert wait_until(lambda: (tmp_path / "ended").exists(), 30.0), "the publisher never ended its run"
        time.sleep(0.2)
        assert publisher.poll() is None, "the node exited without waiting for its frozen reader"
        subscriber.send_signal(signal.SIGCONT)
        output, _ = publisher.communicate(timeout=30)
        assert publisher.returncode == 0, output
    finally:
        subscriber.send_signal(signal.SIGCONT)
        subscriber.send_signal(signal.SIGINT)
        taken, _ = subscriber.communicate(timeout=30)
        if publisher is not None and publisher.poll() is None:
            publisher.kill()
    assert f"taken {COUNT} True" in taken, taken


def test_nodes_load_the_suite_dds_profile_unless_the_environment_names_one(monkeypatch) -> None:
    require_built_workspace()
    monkeypatch.delenv(node_support.DDS_PROFILE_VARIABLE, raising=False)
    node_support.use_suite_dds_profile()
    profile = Path(os.environ[node_support.DDS_PROFILE_VARIABLE])
    assert profile == INSTALL / "uvms_ros" / "share" / "uvms_ros" / "config" / "fastdds.xml"
    namespace = {"dds": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    writer = ElementTree.parse(profile).getroot().find("dds:data_writer", namespace)
    assert writer is not None and writer.get("is_default_profile") == "true"
    period = writer.find("dds:times/dds:heartbeatPeriod", namespace)
    assert (period.findtext("dds:sec", namespaces=namespace), period.findtext("dds:nanosec", namespaces=namespace)) \
        == ("0", "50000000")

    monkeypatch.setenv(node_support.DDS_PROFILE_VARIABLE, "/etc/my_fastdds.xml")
    node_support.use_suite_dds_profile()
    assert os.environ[node_support.DDS_PROFILE_VARIABLE] == "/etc/my_fastdds.xml"
