"""The SROS2 policy made from the suite table: each node may publish and subscribe exactly its table's topics."""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree

import pytest

from uvms_bringup.security_policy import NODE_PUBLISHES, PARAMETER_SERVICES, main, policy_text
from uvms_bringup.suite import NODE_TOPICS, published_topics
from uvms_ros import topics


def _profiles(text: str) -> dict[str, ElementTree.Element]:
    root = ElementTree.fromstring(text.split("\n", 1)[1])
    assert root.tag == "policy" and root.get("version") == "0.2.0"
    out = {}
    for enclave in root.find("enclaves"):
        (profile,) = enclave.find("profiles")
        out[enclave.get("path")] = profile
    return out


def _topics(profile: ElementTree.Element, permission: str) -> list[str]:
    return [topic.text for element in profile.findall("topics") if element.get(permission) == "ALLOW"
            for topic in element]


@pytest.mark.parametrize("namespace", ["", "rov1"])
def test_each_nodes_permissions_are_its_table_row(namespace: str) -> None:
    profiles = _profiles(policy_text(namespace))
    ns = f"/{namespace}" if namespace else ""
    assert set(profiles) == {f"/uvms{ns}/{entry.node}" for entry in NODE_TOPICS.values()}
    for entry in NODE_TOPICS.values():
        profile = profiles[f"/uvms{ns}/{entry.node}"]
        assert profile.get("node") == entry.node and profile.get("ns") == (ns or "/")
        assert _topics(profile, "publish") == [topics.qualified(t, ns) for t in entry.publishes] + list(NODE_PUBLISHES)
        assert _topics(profile, "subscribe") == [topics.qualified(t, ns) for t in entry.subscribes]
        services = [s.text for element in profile.findall("services") if element.get("reply") == "ALLOW"
                    for s in element]
        assert services == [f"~/{name}" for name in PARAMETER_SERVICES]


def test_every_published_suite_topic_has_one_publishing_node_and_readers() -> None:
    profiles = _profiles(policy_text("rov1")).values()
    for topic in published_topics("rov1"):
        writers = [p.get("node") for p in profiles if topic in _topics(p, "publish")]
        readers = [p.get("node") for p in profiles if topic in _topics(p, "subscribe")]
        assert len(writers) == (4 if topic == "/rov1/diagnostics" else 1), (topic, writers)
        assert "uvms_recorder" in readers, topic


def test_the_command_prints_the_policy_and_refuses_a_bad_namespace(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--namespace", "rov2"]) == 0
    assert capsys.readouterr().out == policy_text("rov2")
    with pytest.raises(SystemExit) as refused:
        main(["--namespace", "2x"])
    assert refused.value.code == 2 and "not a ROS namespace" in capsys.readouterr().err
