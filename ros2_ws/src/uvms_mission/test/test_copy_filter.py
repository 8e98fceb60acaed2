"""The recorder's copy filter: a second subscription's copies of the first one's samples are dropped."""

from __future__ import annotations

from uvms_mission.copy_filter import CopyFilter


def test_copies_are_dropped_in_either_order_and_own_samples_kept_after_the_hold() -> None:
    copies: CopyFilter[str] = CopyFilter(hold=1.0)
    copies.first("a", 0.0)
    copies.second("a", "copy of a", 0.1)    # after the first's: dropped
    copies.second("b", "copy of b", 0.2)    # before the first's
    copies.first("b", 0.3)                  # dropped now
    copies.second("x", "foreign x", 0.4)    # the first never receives it
    assert copies.expired(1.0) == []        # still within the hold
    assert copies.expired(1.5) == ["foreign x"]
    assert copies.expired(9.0) == []


def test_forgotten_first_keys_no_longer_drop_and_drain_gives_what_waits() -> None:
    copies: CopyFilter[str] = CopyFilter(hold=1.0)
    copies.first("a", 0.0)
    assert copies.expired(2.0) == []        # "a" forgotten: the second never received it
    copies.second("a", "late a", 2.1)
    copies.second("y", "foreign y", 2.2)
    assert copies.drain() == ["late a", "foreign y"]
    assert copies.drain() == []


def test_equal_payloads_count_as_many_samples() -> None:
    copies: CopyFilter[str] = CopyFilter(hold=1.0)
    copies.first("tick", 0.0)
    copies.first("tick", 0.1)               # the suite sent the same message twice
    copies.second("tick", "copy 1", 0.2)
    copies.second("tick", "copy 2", 0.3)
    copies.second("tick", "foreign replay", 0.4)
    assert copies.expired(5.0) == ["foreign replay"]
