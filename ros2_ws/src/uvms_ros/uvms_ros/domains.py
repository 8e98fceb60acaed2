"""ROS domains and discovery ranges of the suite's runs: a domain of a run's own, reserved on this computer.

A run (the main job, a test session, the soak, the realtime runner) talks on
a ROS domain (``ROS_DOMAIN_ID``) no other run on the computer uses, so two
runs never hear each other. :func:`reserve_domain` takes the lowest free
domain of :data:`AUTO_DOMAINS`; a domain is free when

- no other process holds its lock file ``<lock_dir>/uvms-ros-domain-<d>.lock``
  (an exclusive ``flock`` kept for the reservation's lifetime, released by the
  kernel when the process ends, even on SIGKILL), and
- no DDS participant on this computer uses it: Fast DDS binds the metatraffic
  unicast port ``7410 + 250·d + 2·p`` of participant ``p`` (RTPS port mapping:
  PB 7400, DG 250, PG 2, d1 10); none of the :data:`PROBED_PARTICIPANTS`
  ports is held.

:data:`AUTO_DOMAINS` stops at 101: on Linux the ports of higher domains reach
the ephemeral range (32768 and up), as the ROS 2 documentation warns; 0 is
left out, it is every ROS process's default.

The discovery range (``ROS_AUTOMATIC_DISCOVERY_RANGE``) is ``LOCALHOST`` for
runs on one computer (nothing announced on the network) and ``SUBNET`` for a
suite spread over several hosts (docs/deployment.md).
"""

from __future__ import annotations

import errno
import fcntl
import os
import socket
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

AUTO_DOMAINS = range(1, 102)
PROBED_PARTICIPANTS = 120  # participant indices p whose ports fit the domain's block of 250 (10 + 2·p < 250)
LOCK_DIR_VARIABLE = "UVMS_DOMAIN_LOCK_DIR"  # folder of the lock files (default: the system's temporary folder)
DISCOVERY_VARIABLE = "ROS_AUTOMATIC_DISCOVERY_RANGE"
DISCOVERY_RANGES = {"localhost": "LOCALHOST", "subnet": "SUBNET"}  # --discovery value → ROS_AUTOMATIC_DISCOVERY_RANGE
MAX_DOMAIN = 232  # the highest domain id Fast DDS accepts (its UDP ports stay below 65536)


class DomainError(RuntimeError):
    """No domain could be reserved, or a domain id is out of range."""


@dataclass
class DomainReservation:
    """Domain ``domain`` reserved by this process while ``lock`` (an open, flock-ed file descriptor) is held."""

    domain: int
    lock: int | None  # None: a domain given explicitly, nothing held

    def release(self) -> None:
        """Let other runs take the domain (closing the descriptor drops the lock)."""
        if self.lock is not None:
            os.close(self.lock)
            self.lock = None


def lock_dir() -> Path:
    """The folder of the domains' lock files: ``$UVMS_DOMAIN_LOCK_DIR``, else the system's temporary folder."""
    return Path(os.environ.get(LOCK_DIR_VARIABLE) or tempfile.gettempdir())


def participant_port(domain: int, participant: int) -> int:
    """The metatraffic unicast UDP port of participant ``participant`` of ``domain`` (RTPS default mapping)."""
    return 7410 + 250 * domain + 2 * participant


def local_participants(domain: int) -> int:
    """How many of the :data:`PROBED_PARTICIPANTS` participant ports of ``domain`` a process on this
    computer holds (DDS participants of that domain here)."""
    held = 0
    for participant in range(PROBED_PARTICIPANTS):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            try:
                probe.bind(("0.0.0.0", participant_port(domain, participant)))
            except OSError as error:
                if error.errno != errno.EADDRINUSE:
                    raise
                held += 1
    return held


def domain_in_use(domain: int) -> bool:
    """True when a DDS participant on this computer holds one of the participant ports of ``domain``."""
    return local_participants(domain) > 0


def _try_lock(path: Path) -> int | None:
    """An open descriptor of ``path`` with an exclusive flock, or None when another process holds it."""
    try:
        descriptor = os.open(path, os.O_RDONLY)  # an existing file, another user's too (protected_regular)
    except FileNotFoundError:
        descriptor = os.open(path, os.O_RDONLY | os.O_CREAT, 0o666)
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(descriptor)
        return None
    return descriptor


def reserve_domain(domains: range = AUTO_DOMAINS, folder: Path | None = None) -> DomainReservation:
    """Reserve the lowest free domain of ``domains`` (lock files in ``folder``, default :func:`lock_dir`).

    Raises :class:`DomainError` when every domain is taken.
    """
    folder = folder if folder is not None else lock_dir()
    for domain in domains:
        try:
            lock = _try_lock(folder / f"uvms-ros-domain-{domain}.lock")
        except OSError as error:
            raise DomainError(f"cannot lock {folder / f'uvms-ros-domain-{domain}.lock'}: {error.strerror}") from None
        if lock is None:
            continue
        if domain_in_use(domain):
            os.close(lock)
            continue
        return DomainReservation(domain, lock)
    raise DomainError(f"no free ROS domain in {domains.start}..{domains.stop - 1}: every one is locked by another "
                      f"run (lock files in {folder}) or used by a DDS participant on this computer")


def explicit_domain(text: str) -> int:
    """``text`` as a domain id (0..:data:`MAX_DOMAIN`); DomainError naming it otherwise."""
    try:
        domain = int(text)
    except ValueError:
        raise DomainError(f"ROS domain {text!r} is not an integer") from None
    if not 0 <= domain <= MAX_DOMAIN:
        raise DomainError(f"ROS domain {domain} is outside 0..{MAX_DOMAIN} (the range Fast DDS accepts)")
    return domain


def session_domain() -> DomainReservation:
    """The domain of a run on this computer that may be told one (a test session, the soak):
    ``ROS_DOMAIN_ID`` when set (nothing reserved), else a reserved one (:func:`reserve_domain`); both
    variables written to the environment, localhost discovery unless ``ROS_AUTOMATIC_DISCOVERY_RANGE``
    is set, so that the processes it starts inherit them."""
    given = os.environ.get("ROS_DOMAIN_ID")
    reservation = DomainReservation(explicit_domain(given), None) if given else reserve_domain()
    os.environ["ROS_DOMAIN_ID"] = str(reservation.domain)
    os.environ.setdefault(DISCOVERY_VARIABLE, DISCOVERY_RANGES["localhost"])
    return reservation


@contextmanager
def private_domain(domain: int | None = None) -> Iterator[int]:
    """``ROS_DOMAIN_ID`` = ``domain`` (default: one reserved for the block) and localhost discovery in
    this process's environment for the block (processes started in it inherit them); both restored after."""
    saved = {name: os.environ.get(name) for name in ("ROS_DOMAIN_ID", DISCOVERY_VARIABLE)}
    reservation = reserve_domain() if domain is None else DomainReservation(explicit_domain(str(domain)), None)
    os.environ["ROS_DOMAIN_ID"] = str(reservation.domain)
    os.environ[DISCOVERY_VARIABLE] = DISCOVERY_RANGES["localhost"]
    try:
        yield reservation.domain
    finally:
        reservation.release()
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
