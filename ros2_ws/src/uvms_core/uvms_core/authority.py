"""Command authority of one topic: which of its publishers a reader takes messages from.

Every suite topic has an owner (the suite's node that writes it). A reader
knows the owner by name only, ``/namespace/name`` (one or a few alternatives,
e.g. the sim or the bridge for the joint states), and sees two things:

- the topic's publishers in the ROS graph, each an endpoint GID and the
  node that created it (the node may not be known yet: discovery of the
  endpoint and of its node's name are separate messages);
- per message, the publication sequence number of its writer (DDS numbers
  each writer's samples 1, 2, 3, ...; it says nothing about which writer).

:class:`TopicAuthority` turns these into a verdict per message:

- ``ACCEPT``: the topic has exactly one publisher, it is of an owner node
  (the *trusted* writer), and the message's sequence number is above the
  last one accepted (a writer's numbers only grow; a lower one came from
  another writer, e.g. one swapped in between two graph looks: every message
  is then held until the graph shows a change, or for :data:`UNKNOWN_GRACE` s);
- ``PEND``: some publisher's node is not known yet; nothing says the
  message is foreign, but nothing says it is the owner's either: the
  reader keeps it until the graph says (then ``release``);
- ``HOLD``: a second publisher is on the topic (a foreign node, a second
  node with the owner's name, or, while no writer is trusted, more than one
  owner node), or left less than :data:`SETTLE` s ago, or the sequence went
  backwards: the message is discarded, since no message can be told apart
  from the stranger's. Nodes hold: they
  never adopt what they cannot attribute.

A second writer of the owner's name while the trusted one is still in the
graph is held for :data:`SUCCESSION` s: when the numbers of what arrives
meanwhile only grow (one writer), the trusted one is taken as dead (a killed
node lingers in the graph until its DDS lease ends) and the new one as its
successor (a restart); numbers that go back show two live writers, and the
new one is foreign. Each second publisher is reported once
(:class:`ForeignPublisher`), not once per message. A reader of kept samples
(a latched topic) has no succession (``succession=None``): a latched writer
writes too seldom for its numbering to tell a dead writer from a live one.

Without DDS-Security anyone on the domain can create a node of the owner's
name; this guards against mistakes and stray publishers, it is not
authentication.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Iterable, Sequence

UNKNOWN = "unknown"  # the publisher of a foreign-publisher report whose node is not known
# s a publisher's node may stay unknown in the graph before it counts as foreign (a plain DDS writer has
# no ROS node; a ROS node's name follows its endpoints within milliseconds to a second on a loaded host)
UNKNOWN_GRACE = 3.0
# s a second writer of the owner's name must write alone (nothing continues the trusted writer's numbering)
# before it is taken as the owner's successor: the trusted one died (a node killed with SIGKILL stays in the
# graph until its DDS lease ends, about 20 s) and was restarted
SUCCESSION = 2.0
# s after a second publisher left during which messages are still held: what it wrote before it left may
# still be on its way to the reader (a fast writer leaves a queue behind)
SETTLE = 0.25


class Verdict(Enum):
    """What the reader does with one message."""

    ACCEPT = "accept"
    PEND = "pend"
    HOLD = "hold"


@dataclass(frozen=True)
class Publisher:
    """One publisher of the topic in the graph: its endpoint GID (hex) and node (``/ns/name``; None: unknown)."""

    gid: str
    node: str | None


@dataclass(frozen=True)
class ForeignPublisher:
    """A publisher the reader does not take messages from, with the reason (reported once)."""

    topic: str
    publisher: str  # ``/namespace/name`` or :data:`UNKNOWN`
    gid: str        # hex; empty when the writer is not in the graph (seen by its sequence numbers only)
    reason: str
    successor: bool = False  # not foreign: taken as the owner's successor (its predecessor fell silent)


def qualified_node(namespace: str, name: str) -> str:
    """``/namespace/name`` of a node (``/name`` in the root namespace)."""
    return namespace.rstrip("/") + "/" + name


def resolve_owners(owners: str, namespace: str) -> frozenset[str]:
    """The fully qualified owner names of a comma-separated ``owners`` parameter.

    A name without a leading ``/`` is resolved in ``namespace`` (the reader's own);
    ``/ns/name`` stays as it is. Raises ValueError for an empty list or an empty name.
    """
    names = [name.strip() for name in owners.split(",")]
    if not any(names) or not all(names):
        raise ValueError(f"owner {owners!r}: give one or more node names, comma-separated")
    return frozenset(name if name.startswith("/") else qualified_node(namespace, name) for name in names)


class TopicAuthority:
    """The owner policy of one topic for one reader (see the module docstring)."""

    def __init__(self, topic: str, owners: Iterable[str], unknown_grace: float = UNKNOWN_GRACE,
                 settle: float = SETTLE, succession: float | None = SUCCESSION) -> None:
        self.topic = topic
        self.owners = frozenset(owners)
        self.unknown_grace = unknown_grace
        self.settle = settle
        self.succession = succession
        self._successors: dict[str, tuple[float, str]] = {}  # GID -> (since (s), node): owner-named writers
        # beside the trusted one, not reported yet
        self._trusted_alive = False     # two writers' numberings interleaved since a successor came
        self._window_last = 0           # the highest sequence number held since a successor came
        self._departed: set[str] = set()  # trusted writers presumed dead (their successor took over)
        self._settled_at = -float("inf")  # held until then (s): a second publisher left shortly before
        self._unknown_since: dict[str, float] = {}  # GID -> time (s) its node was first not known
        self.publisher_count = 0        # publishers in the last graph seen
        self.trusted: str | None = None  # GID of the owner's writer messages are taken from
        self._last_sequence = 0         # of the trusted writer's last accepted message
        self._blocked = False           # a second publisher is on the topic
        self._unidentified = True       # no trusted writer yet, or a publisher of unknown node
        self._reported: set[str] = set()  # GIDs reported as foreign, and trusted writers whose sequence broke
        self._reports: list[ForeignPublisher] = []
        self._suspect: tuple[float, frozenset[str]] | None = None  # since when, and the GIDs then: a sequence broke
        self._gids: frozenset[str] = frozenset()
        self.held = 0                   # messages discarded (HOLD)

    @property
    def clear(self) -> bool:
        """True when messages are accepted: one publisher, the owner's, identified, its sequence unbroken."""
        return not self._blocked and not self._unidentified and self._suspect is None

    @property
    def watched(self) -> bool:
        """True while the graph should be looked at again without waiting for a message: a second publisher
        is there (it may be swapped for the owner without the count changing), or a sequence broke."""
        return self._blocked or self._suspect is not None

    @property
    def blocked(self) -> bool:
        """True while a second publisher is on the topic (messages are discarded)."""
        return self._blocked

    def reports(self) -> list[ForeignPublisher]:
        """The second publishers seen since the last call, each once over the reader's life."""
        reports, self._reports = self._reports, []
        return reports

    def observe(self, publishers: Sequence[Publisher], now: float) -> None:
        """Take the topic's publishers from the graph at time ``now`` (s, monotonic); second publishers go
        to :meth:`reports`. A publisher whose node stays unknown :attr:`unknown_grace` s is a second one."""
        self.publisher_count = len(publishers)
        self._departed &= {p.gid for p in publishers}  # a departed writer still in the graph is ignored
        publishers = [p for p in publishers if p.gid not in self._departed]
        self._gids = frozenset(p.gid for p in publishers)
        suspect = self._suspect
        if suspect is not None and (self._gids != suspect[1] or now - suspect[0] > self.unknown_grace):
            self._suspect = None  # the graph changed (the new state decides), or the stray writer never showed
        self._unknown_since = {p.gid: self._unknown_since.get(p.gid, now) for p in publishers if p.node is None}
        expired = {gid for gid, since in self._unknown_since.items() if now - since > self.unknown_grace}
        owned = [p for p in publishers if p.node in self.owners]
        if self.trusted not in {p.gid for p in owned}:
            # The trusted writer left (or there is none yet): the owner's only writer, if one, is trusted.
            self.trusted = owned[0].gid if len(owned) == 1 else None
            self._last_sequence = 0
        self._successors = {p.gid: self._successors.get(p.gid, (now, str(p.node))) for p in owned
                            if self.succession is not None and self.trusted is not None and p.gid != self.trusted
                            and p.gid not in self._reported}
        if not self._successors:
            self._trusted_alive, self._window_last = False, 0
        elif len(self._successors) == 1 and not self._trusted_alive and self.succession is not None:
            ((gid, (since, node)),) = self._successors.items()
            if now - since >= self.succession:
                self._departed.add(str(self.trusted))
                self._reports.append(ForeignPublisher(
                    self.topic, node, gid, f"nothing continued its "
                    f"predecessor's messages for {self.succession:g} s: taken as the owner", successor=True))
                self._reported.add(gid)
                self.trusted, self._last_sequence, self._successors = gid, 0, {}
        second = [p for p in publishers if (p.node is not None or p.gid in expired)
                  and p.gid != self.trusted and p.gid not in self._departed]
        if self._blocked and not second:
            self._settled_at = now + self.settle
        self._blocked = bool(second)
        self._unidentified = self.trusted is None or bool(self._unknown_since)
        self._report_second(second)

    def _report_second(self, second: Sequence[Publisher]) -> None:
        """Report the second publishers not reported yet (a possible successor only once two writers showed)."""
        for p in second:
            if p.gid in self._reported or (p.gid in self._successors and not self._trusted_alive
                                           and len(self._successors) == 1):
                continue
            self._reported.add(p.gid)
            reason = (f"its node is not known in the graph after {self.unknown_grace:g} s" if p.node is None else
                      f"a second node named {p.node}" if p.node in self.owners and self.trusted is not None else
                      f"more than one owner node ({sorted(self.owners)})" if p.node in self.owners else
                      f"not the owner ({', '.join(sorted(self.owners))})")
            self._reports.append(ForeignPublisher(self.topic, p.node or UNKNOWN, p.gid, reason))

    def restart_sequence(self) -> None:
        """The reader was created again, after the second publisher left: the trusted writer's kept samples
        come again, from any number, and none of the departed writer's can reach the new reader."""
        self._last_sequence = 0
        self._settled_at = -float("inf")

    def verdict(self, sequence: int, now: float) -> Verdict:
        """The verdict at ``now`` (s) on a message whose writer numbered it ``sequence`` (the graph as last
        observed)."""
        if self._blocked or self._suspect is not None or now < self._settled_at:
            self.held += 1
            if self._successors and not self._trusted_alive:
                if sequence > self._window_last:
                    self._window_last = sequence
                else:  # two numberings interleave: the trusted writer goes on beside its namesake
                    self._trusted_alive = True
                    self._report_second([Publisher(gid, node) for gid, (_, node) in self._successors.items()])
            return Verdict.HOLD
        if self._unidentified:
            return Verdict.PEND
        if sequence <= self._last_sequence:
            self.held += 1
            self._suspect = (now, self._gids)
            key = f"sequence:{self.trusted}"
            if key not in self._reported:
                self._reported.add(key)
                self._reports.append(ForeignPublisher(
                    self.topic, UNKNOWN, "", f"a writer not in the graph: sequence number {sequence} after "
                    f"{self._last_sequence} of the owner's writer"))
            return Verdict.HOLD
        self._last_sequence = sequence
        return Verdict.ACCEPT
