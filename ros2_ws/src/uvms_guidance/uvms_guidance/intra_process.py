"""Intra-process delivery: messages between nodes of one process handed over as Python objects.

rclpy has no counterpart of rclcpp's intra-process communication: two nodes of
one process talk through the middleware, so every message from one to the
other is copied into the reader's history, taken, deserialised and converted
back to Python, and its callback is an executor event of its own. In the
suite container (:mod:`uvms_sim.suite_container`) a lockstep tick makes three
such hops in series (sim → mission → guidance → sim). Handing the message
objects over instead made §7.1.1 in that container 0.98–1.10 times as fast
in four runs of ``scripts/bench_suite.py --layouts composed --baseline``
(README): little, since the hop was not the bound. It also frees the hosted
nodes from DDS discovery among themselves: no message between them is lost
to a late match.

An :class:`IntraProcessBus` routes chosen topics (the lockstep streams) among
the :class:`~uvms_guidance.node_support.CountingNode` objects built with it,
as ``rclcpp``'s ``use_intra_process_comms`` does:

- a publisher on a routed topic is still a DDS publisher (a recorder,
  ``ros2 topic echo`` or a bridge in another process hears every message as
  before); each ``publish`` also queues the message object itself for the
  process's subscriptions of that topic;
- a subscription to a routed topic is not a DDS reader: it hears the
  process's publishers of that topic only, never another process's
  (:class:`IntraProcessSubscription`);
- matching counts add up both worlds: a publisher's
  ``get_subscription_count()`` is its DDS readers plus the process's
  subscriptions, a routed subscription's ``get_publisher_count()`` the
  process's publishers, so a node's start conditions read the same in one
  process as in several.

Delivery keeps DDS's order and timing semantics for the nodes: queued messages
go out in publish order, after the publishing callback has returned, from an
executor task (one per round of deliveries, so timers and DDS events run in
between), never from inside ``publish``. Every subscription of a topic gets the
same message object: a published message must not be changed afterwards, by
its publisher or a subscriber (the suite's nodes build a new message per
publish and only read what they receive). An exception raised by a callback is
kept (:attr:`IntraProcessBus.failure`) and raised again by
:func:`~uvms_guidance.node_support.run_nodes` from its spin loop, as an
exception from a subscription callback would be. An exception is never let out
of a task: rclpy Jazzy's ``EventsExecutor`` can crash on one (a segmentation
fault in ``spin_once``, seen with a lone node whose task raises).
"""

from __future__ import annotations

from collections import deque
from typing import Any, Callable, Iterable

from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.publisher import Publisher


class IntraProcessError(ValueError):
    """A routed topic was used in a way in-process delivery cannot serve (type clash, raw subscription)."""


class IntraProcessSubscription:
    """A subscription to a routed topic: no DDS reader, its callback fed by the bus.

    It has the attributes of an rclpy ``Subscription`` the suite's nodes use.
    """

    def __init__(self, bus: IntraProcessBus, topic_name: str, msg_type: Any, callback: Callable[[Any], None]) -> None:
        self._bus = bus
        self.topic_name = topic_name
        self.msg_type = msg_type
        self.callback = callback

    def get_publisher_count(self) -> int:
        """The publishers of this topic in the process (another process's cannot reach it)."""
        return self._bus.publisher_count(self.topic_name)


class IntraProcessBus:
    """Routes ``topic_names`` (as the nodes ask for them, before remapping) among the nodes built with it.

    A topic is keyed by its name as each node resolves it (remapping applies as
    over DDS). :meth:`start` hands the bus the executor the nodes spin on;
    messages published before that wait in the queue.
    """

    def __init__(self, topic_names: Iterable[str]) -> None:
        self._routed = frozenset(topic_names)
        self._types: dict[str, Any] = {}
        self._publishers: dict[str, int] = {}
        self._subscriptions: dict[str, list[IntraProcessSubscription]] = {}
        self._queue: deque[tuple[Callable[[Any], None], Any]] = deque()
        self._executor: Executor | None = None
        self._scheduled = False
        self.failure: BaseException | None = None  # the first exception a delivered callback raised

    def routes(self, topic: str) -> bool:
        """Whether a node's publishers and subscriptions of ``topic`` (its name before remapping) are routed."""
        return topic in self._routed

    def publisher_count(self, topic_name: str) -> int:
        """Routed publishers of the resolved ``topic_name`` in the process."""
        return self._publishers.get(topic_name, 0)

    def subscription_count(self, topic_name: str) -> int:
        """Routed subscriptions of the resolved ``topic_name`` in the process."""
        return len(self._subscriptions.get(topic_name, ()))

    def subscribe(self, node: Node, msg_type: Any, topic: str, callback: Callable[[Any], None],
                  raw: bool = False) -> IntraProcessSubscription:
        """A routed subscription of ``node`` to ``topic``, delivering message objects to ``callback``."""
        name = node.resolve_topic_name(topic)
        if raw:
            raise IntraProcessError(f"{node.get_name()}: {name} is delivered in-process, as messages, "
                                    "so it cannot be subscribed raw (serialised)")
        self._check_type(node, name, msg_type)
        subscription = IntraProcessSubscription(self, name, msg_type, callback)
        self._subscriptions.setdefault(name, []).append(subscription)
        return subscription

    def add_publisher(self, node: Node, publisher: Publisher) -> None:
        """Make ``publisher`` (a DDS publisher of ``node`` on a routed topic) also deliver in-process.

        Its ``publish`` and ``get_subscription_count`` are wrapped on the instance.
        """
        name = publisher.topic_name
        self._check_type(node, name, publisher.msg_type)
        self._publishers[name] = self._publishers.get(name, 0) + 1
        publish, count = publisher.publish, publisher.get_subscription_count
        subscriptions = self._subscriptions.setdefault(name, [])

        def publish_in_process_too(message: Any) -> None:
            publish(message)
            if subscriptions:
                self._queue.extend((subscription.callback, message) for subscription in subscriptions)
                self._schedule()

        publisher.publish = publish_in_process_too
        publisher.get_subscription_count = lambda: count() + len(subscriptions)

    def start(self, executor: Executor) -> None:
        """Deliver from now on through tasks of ``executor`` (the one every routed node spins on)."""
        self._executor = executor
        if self._queue:
            self._schedule()

    def raise_failure(self) -> None:
        """Raise the exception a delivered callback raised, if any (from the spin loop)."""
        if self.failure is not None:
            raise self.failure

    def _check_type(self, node: Node, name: str, msg_type: Any) -> None:
        known = self._types.setdefault(name, msg_type)
        if known is not msg_type:
            raise IntraProcessError(f"{node.get_name()}: {name} is routed in-process as {known.__name__}, "
                                    f"not {msg_type.__name__}")

    def _schedule(self) -> None:
        if self._executor is not None and not self._scheduled and self.failure is None:
            self._scheduled = True
            self._executor.create_task(self._deliver)

    def _deliver(self) -> None:
        """One round: the messages queued before it, in order; later ones go in the next round."""
        self._scheduled = False
        for _ in range(len(self._queue)):
            callback, message = self._queue.popleft()
            try:
                callback(message)
            except BaseException as error:  # noqa: BLE001 - kept for the spin loop, see the module docstring
                self.failure = error
                self._queue.clear()
                return
        if self._queue:
            self._schedule()
