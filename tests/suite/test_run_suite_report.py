"""The main job's verdict: every expected publisher seen, no node died."""

from __future__ import annotations

from uvms_mission.run_suite import TopicObservation, summarise


def _healthy() -> list[TopicObservation]:
    return [
        TopicObservation("/clock", "uvms_sim", messages=10, publishers={"uvms_sim"}, first_arrival=0.1),
        TopicObservation("/uvms/operating_state", "uvms_mission", messages=1, publishers={"uvms_mission"}, first_arrival=0.2),
    ]


def test_healthy_run_passes() -> None:
    lines, ok = summarise(_healthy(), {"uvms_sim/sim_node": None})
    assert ok
    assert lines[-1] == "suite talked over DDS: yes"


def test_silent_topic_fails_and_is_marked() -> None:
    observations = _healthy()
    observations[1].messages = 0
    lines, ok = summarise(observations, {})
    assert not ok
    assert any("/uvms/operating_state" in line and "expected messages from uvms_mission" in line for line in lines)


def test_wrong_publisher_fails() -> None:
    observations = _healthy()
    observations[0].publishers = {"someone_else"}
    _, ok = summarise(observations, {})
    assert not ok


def test_dead_node_fails_with_its_exit_code() -> None:
    lines, ok = summarise(_healthy(), {"uvms_guidance/guidance_node": 2})
    assert not ok
    assert "node uvms_guidance/guidance_node exited early with code 2" in lines
