"""The owner policy of a topic (uvms_core.authority): who is trusted, what is accepted, held or kept pending."""

from __future__ import annotations

import pytest

from uvms_core.authority import (
    SETTLE,
    SUCCESSION,
    UNKNOWN,
    Publisher,
    TopicAuthority,
    Verdict,
    qualified_node,
    resolve_owners,
)

TOPIC = "/uvms/active_chain"
MISSION = Publisher("01aa", "/uvms_mission")
ROGUE = Publisher("02bb", "/rogue")
SECOND_MISSION = Publisher("03cc", "/uvms_mission")
NAMELESS = Publisher("04dd", None)


def authority(*publishers: Publisher, now: float = 0.0) -> TopicAuthority:
    policy = TopicAuthority(TOPIC, {"/uvms_mission"})
    policy.observe(list(publishers), now)
    return policy


def test_the_owners_only_writer_is_trusted_and_its_growing_sequence_accepted() -> None:
    policy = authority(MISSION)
    assert policy.clear and policy.trusted == MISSION.gid
    assert [policy.verdict(n, 0.0) for n in (1, 2, 5)] == [Verdict.ACCEPT] * 3
    assert policy.reports() == []


def test_a_sequence_going_backwards_holds_everything_until_the_graph_changes_or_the_grace_ends() -> None:
    policy = authority(MISSION)
    assert policy.verdict(10, 0.0) is Verdict.ACCEPT
    assert policy.verdict(3, 0.1) is Verdict.HOLD  # another writer, not in the graph (yet)
    assert policy.verdict(11, 0.2) is Verdict.HOLD and policy.watched and not policy.clear
    (report,) = policy.reports()
    assert (report.topic, report.publisher, report.gid) == (TOPIC, UNKNOWN, "")
    assert "sequence number 3 after 10" in report.reason
    policy.observe([MISSION], 1.0)  # the graph unchanged, within the grace: still held
    assert policy.verdict(12, 1.0) is Verdict.HOLD
    policy.observe([MISSION], 3.2)  # the stray writer never showed: the owner's writer is taken from again
    assert policy.clear and policy.verdict(13, 3.2) is Verdict.ACCEPT
    assert policy.reports() == [] and policy.held == 3


def test_an_owner_swapped_for_a_stranger_between_two_looks_is_caught() -> None:
    policy = authority(MISSION)
    assert policy.verdict(500, 0.0) is Verdict.ACCEPT
    assert policy.verdict(1, 0.1) is Verdict.HOLD  # the stranger's first message, the count unchanged
    policy.observe([ROGUE], 0.2)  # the graph shows the swap
    assert policy.blocked and policy.trusted is None and policy.verdict(2, 0.2) is Verdict.HOLD
    assert [r.gid for r in policy.reports()] == ["", ROGUE.gid]


def test_a_foreign_publisher_holds_every_message_and_is_reported_once() -> None:
    policy = authority(MISSION)
    assert policy.verdict(1, 0.0) is Verdict.ACCEPT
    policy.observe([MISSION, ROGUE], 1.0)
    assert policy.blocked and not policy.clear
    assert [policy.verdict(n, 0.0) for n in (2, 3, 1)] == [Verdict.HOLD] * 3  # the owner's too: none can be told apart
    (report,) = policy.reports()
    assert (report.publisher, report.gid) == ("/rogue", ROGUE.gid) and "not the owner (/uvms_mission)" in report.reason
    policy.observe([MISSION, ROGUE], 2.0)
    assert policy.reports() == []  # once per publisher, not per look
    policy.observe([MISSION], 3.0)  # the stranger left: what it sent may still be on its way, then the owner's
    assert policy.clear and policy.verdict(40, 3.1) is Verdict.HOLD  # writer is taken from again
    assert policy.verdict(4, 3.0 + SETTLE) is Verdict.ACCEPT


def test_a_second_live_node_of_the_owners_name_is_foreign() -> None:
    policy = authority(MISSION)
    assert policy.verdict(100, 0.0) is Verdict.ACCEPT
    policy.observe([MISSION, SECOND_MISSION], 1.0)
    assert policy.blocked and policy.trusted == MISSION.gid and policy.reports() == []
    assert policy.verdict(101, 1.1) is Verdict.HOLD  # the first one goes on ...
    assert policy.reports() == []
    assert policy.verdict(1, 1.2) is Verdict.HOLD  # ... and the newcomer numbers its own: two live writers
    (report,) = policy.reports()
    assert report.gid == SECOND_MISSION.gid and not report.successor
    assert "a second node named /uvms_mission" in report.reason
    policy.observe([MISSION, SECOND_MISSION], 1.0 + SUCCESSION + 1.0)
    assert policy.blocked and policy.trusted == MISSION.gid  # never taken as a successor
    # The first leaves: the only owner writer left is trusted, with its own numbering from 1.
    policy.observe([SECOND_MISSION], 5.0)
    assert policy.clear and policy.trusted == SECOND_MISSION.gid
    assert policy.verdict(1, 5.0 + SETTLE) is Verdict.ACCEPT


def test_a_restarted_owner_succeeds_its_silent_predecessor_still_in_the_graph() -> None:
    """A node killed with SIGKILL stays in the graph until its DDS lease ends; its restart writes alone."""
    policy = authority(MISSION)
    assert policy.verdict(500, 0.0) is Verdict.ACCEPT
    policy.observe([MISSION, SECOND_MISSION], 1.0)
    # The new one's numbers only grow, past the dead one's too: one writer.
    assert [policy.verdict(n, 1.0 + n / 1000) for n in (1, 2, 499, 500, 501)] == [Verdict.HOLD] * 5
    policy.observe([MISSION, SECOND_MISSION], 1.0 + SUCCESSION)
    (report,) = policy.reports()
    assert report.successor and report.gid == SECOND_MISSION.gid and "taken as the owner" in report.reason
    assert policy.trusted == SECOND_MISSION.gid and policy.clear
    policy.observe([MISSION, SECOND_MISSION], 4.0)  # the dead one lingers: ignored
    assert policy.clear and policy.reports() == []
    assert policy.verdict(3, 4.0) is Verdict.ACCEPT
    policy.observe([SECOND_MISSION], 20.0)  # its lease ran out
    assert policy.clear and policy.verdict(4, 20.0) is Verdict.ACCEPT


def test_two_owner_nodes_at_once_trust_neither() -> None:
    policy = authority(MISSION, SECOND_MISSION)
    assert policy.trusted is None and policy.blocked
    assert policy.verdict(1, 0.0) is Verdict.HOLD
    assert sorted(r.gid for r in policy.reports()) == [MISSION.gid, SECOND_MISSION.gid]


def test_a_publisher_of_unknown_node_keeps_messages_pending_until_named_or_its_grace_ends() -> None:
    policy = authority(NAMELESS, now=0.0)
    assert policy.verdict(1, 0.0) is Verdict.PEND and not policy.blocked
    policy.observe([Publisher(NAMELESS.gid, "/uvms_mission")], 0.5)  # its node's name arrived: the owner
    assert policy.clear and policy.verdict(1, 0.0) is Verdict.ACCEPT

    policy = authority(MISSION, NAMELESS, now=0.0)
    assert policy.verdict(1, 0.0) is Verdict.PEND
    policy.observe([MISSION, NAMELESS], 2.9)
    assert policy.verdict(2, 0.0) is Verdict.PEND and policy.reports() == []
    policy.observe([MISSION, NAMELESS], 3.1)  # never named (a plain DDS writer): foreign
    assert policy.blocked and policy.verdict(3, 0.0) is Verdict.HOLD
    (report,) = policy.reports()
    assert (report.publisher, report.gid) == (UNKNOWN, NAMELESS.gid) and "not known in the graph" in report.reason


def test_no_publisher_in_the_graph_yet_keeps_messages_pending() -> None:
    policy = authority()
    assert not policy.clear and not policy.blocked and policy.verdict(1, 0.0) is Verdict.PEND


def test_owner_names_resolve_in_the_readers_namespace() -> None:
    assert resolve_owners("uvms_sim, uvms_bridge", "/rov1") == {"/rov1/uvms_sim", "/rov1/uvms_bridge"}
    assert resolve_owners("uvms_guidance", "/") == {"/uvms_guidance"}
    assert resolve_owners("/elsewhere/relay", "/rov1") == {"/elsewhere/relay"}
    assert qualified_node("/", "uvms_sim") == "/uvms_sim" and qualified_node("/a/b", "n") == "/a/b/n"
    for bad in ("", " ", "uvms_sim,,uvms_bridge"):
        with pytest.raises(ValueError, match="give one or more node names"):
            resolve_owners(bad, "/")


def test_a_reader_created_again_after_a_stranger_left_takes_the_owners_kept_samples_at_once() -> None:
    policy = authority(MISSION)
    assert policy.verdict(2, 0.0) is Verdict.ACCEPT
    policy.observe([MISSION, ROGUE], 1.0)
    policy.observe([MISSION], 2.0)
    policy.restart_sequence()  # the owner's latched sample, numbered 2 or 3, comes again to the new reader
    assert policy.verdict(2, 2.0) is Verdict.ACCEPT


def test_without_succession_a_second_node_of_the_owners_name_is_foreign_at_once() -> None:
    policy = TopicAuthority(TOPIC, {"/uvms_mission"}, succession=None)
    policy.observe([MISSION], 0.0)
    policy.observe([MISSION, SECOND_MISSION], 1.0)
    (report,) = policy.reports()
    assert report.gid == SECOND_MISSION.gid and not report.successor
    policy.observe([MISSION, SECOND_MISSION], 10.0)
    assert policy.blocked and policy.trusted == MISSION.gid
