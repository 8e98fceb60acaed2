"""A recorded main job: one time base on ``/diagnostics`` (in lockstep every node stamps its diagnostics with
sim time), and a bag that rosbags reads whole (the recorder stores the DDS payloads as received)."""

from __future__ import annotations

from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from support.suite_runs import SCENARIO, run_main_job
from uvms_core.lockstep import NANOSECONDS_PER_SECOND
from uvms_core.scenario import load_scenario
from uvms_mission.bag import bag_info, decode_messages
from uvms_ros import topics

pytestmark = pytest.mark.dds

STAMP_MARGIN = 0.5  # s past the scenario's end a stamp may lie (the counts reported at the stop)
REPORTING_NODES = ("uvms_sim", "uvms_mission", "uvms_guidance")


def test_every_node_stamps_its_diagnostics_with_sim_time(tmp_path: Path) -> None:
    result = run_main_job(tmp_path, "--no-review")
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    duration = load_scenario(SCENARIO).spec.time.duration
    stamps: dict[str, list[float]] = {}
    for message, decoded in decode_messages(tmp_path / "bag"):
        if message.topic != topics.DIAGNOSTICS:
            continue
        stamp = decoded.header.stamp.sec + decoded.header.stamp.nanosec / NANOSECONDS_PER_SECOND
        for status in decoded.status:
            stamps.setdefault(status.name.split(":", 1)[0], []).append(stamp)
    assert set(REPORTING_NODES) <= set(stamps), sorted(stamps)
    outside = {node: [s for s in values if not 0.0 <= s <= duration + STAMP_MARGIN]
               for node, values in stamps.items()}
    assert not any(outside.values()), {node: values[:5] for node, values in outside.items() if values}
    read = 0
    with AnyReader([tmp_path / "bag"], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, _time, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            read += 1
    assert read == bag_info(tmp_path / "bag").message_count
