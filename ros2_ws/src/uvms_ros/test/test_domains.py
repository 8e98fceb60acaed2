"""Domain reservation: lock files keep concurrent runs apart; a domain a participant uses is skipped."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest

from uvms_ros.domains import (
    DomainError,
    domain_in_use,
    explicit_domain,
    participant_port,
    reserve_domain,
)

DOMAINS = range(180, 184)  # above the automatic range: no other run of the suite locks these


def test_concurrent_reservations_take_distinct_domains(tmp_path: Path) -> None:
    first = reserve_domain(DOMAINS, tmp_path)
    second = reserve_domain(DOMAINS, tmp_path)
    assert first.domain != second.domain
    first.release()
    third = reserve_domain(DOMAINS, tmp_path)
    assert third.domain == first.domain  # the lowest free one again
    second.release()
    third.release()


def test_a_domain_whose_participant_port_is_bound_is_skipped(tmp_path: Path) -> None:
    free = reserve_domain(DOMAINS, tmp_path)
    domain = free.domain
    free.release()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as participant:
        participant.bind(("0.0.0.0", participant_port(domain, 1)))
        assert domain_in_use(domain)
        reservation = reserve_domain(range(domain, DOMAINS.stop), tmp_path)
        assert reservation.domain != domain
        reservation.release()


def test_every_domain_locked_is_a_clear_error(tmp_path: Path) -> None:
    held = [reserve_domain(range(190, 192), tmp_path) for _ in range(2)]
    with pytest.raises(DomainError, match="no free ROS domain in 190..191"):
        reserve_domain(range(190, 192), tmp_path)
    for reservation in held:
        reservation.release()


@pytest.mark.parametrize(("text", "reason"), [("x", "not an integer"), ("233", "outside 0..232"), ("-1", "outside")])
def test_explicit_domains_are_checked(text: str, reason: str) -> None:
    with pytest.raises(DomainError, match=reason):
        explicit_domain(text)
    assert explicit_domain("42") == 42
