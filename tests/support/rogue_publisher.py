r"""A stranger on the suite's domain: a node that publishes on one suite topic, as the probes of issue 23 did.

Run as a process::

    python tests/support/rogue_publisher.py --kind reference --name rogue --after 300 --count 60 --rate 50

It waits until it has seen ``--after`` messages of ``/uvms/joint_states`` (so
it joins a run in progress), creates its publisher under node ``--name``,
waits until a reader matched it, publishes for ``--count`` periods of
``--rate`` Hz, then leaves the graph (destroys its node) and exits 0, printing
``rogue: published N``. Kinds:

==========  ==================================================================
reference   ``/uvms/reference_joint_states``: the hardware joints of the last
            q_a seen plus ``--offset``, stamped ``--stamp`` s (default: the
            stamp of that q_a, the tick in flight)
joints      ``/uvms/joint_states``: the last q_a seen plus ``--offset``, stamped
            ``--stamp`` s (a future time, say)
chain       ``/uvms/active_chain`` (latched, once): the mission's chain as
            received, revision ``--revision``, scenario name ``ROGUE``; then
            every task-reference sample the mission publishes, republished
            tagged ``--revision`` with ``--offset`` on every position
==========  ==================================================================
"""

from __future__ import annotations

import argparse
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from uvms_msgs.msg import ActiveChain, TaskReference

from uvms_ros import topics

NANOSECONDS = 1_000_000_000


def main(argv: list[str] | None = None) -> int:
    """Publish as the options say, then leave; 0, or 1 when the run or a reader never came."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", choices=("reference", "joints", "chain"), required=True)
    parser.add_argument("--name", default="rogue", help="node name")
    parser.add_argument("--after", type=int, default=0, help="q_a messages to see before publishing")
    parser.add_argument("--count", type=int, default=20, help="periods to publish for (one message each, or "
                        "the samples that came in the period)")
    parser.add_argument("--rate", type=float, default=50.0, help="Hz")
    parser.add_argument("--offset", type=float, default=2.0, help="added to every position (m or rad)")
    parser.add_argument("--stamp", type=float, default=None, help="stamp (s) of reference/joints messages")
    parser.add_argument("--revision", type=int, default=1001)
    parser.add_argument("--match-timeout", type=float, default=30.0, help="s to wait for a reader")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)

    rclpy.init(args=["--ros-args", "--disable-rosout-logs"])
    node = rclpy.create_node(args.name)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    seen: list[JointState] = []
    chains: list[ActiveChain] = []
    samples: list[TaskReference] = []
    node.create_subscription(JointState, topics.JOINT_STATES, seen.append, topics.live_stream_qos())
    if args.kind == "chain":
        node.create_subscription(ActiveChain, topics.ACTIVE_CHAIN, chains.append, topics.latched_qos())
        node.create_subscription(TaskReference, topics.TASK_REFERENCE, samples.append, topics.live_stream_qos())

    def spin_until(condition, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not condition():
            executor.spin_once(timeout_sec=0.01)
        return condition()

    published = 0
    try:
        if not spin_until(lambda: len(seen) >= max(1, args.after) and (args.kind != "chain" or chains), 120.0):
            print(f"rogue: saw {len(seen)} joint states and {len(chains)} chains, never started", flush=True)
            return 1
        topic, kind, qos = {"reference": (topics.REFERENCE_JOINT_STATES, JointState, topics.stream_qos()),
                            "joints": (topics.JOINT_STATES, JointState, topics.stream_qos()),
                            "chain": (topics.ACTIVE_CHAIN, ActiveChain, topics.latched_qos())}[args.kind]
        publisher = node.create_publisher(kind, topic, qos)
        sample_publisher = node.create_publisher(TaskReference, topics.TASK_REFERENCE, topics.stream_qos()) \
            if args.kind == "chain" else None
        if not spin_until(lambda: publisher.get_subscription_count() >= 1, args.match_timeout):
            print("rogue: no reader matched", flush=True)
            return 1
        if args.kind == "chain":
            chain = chains[-1]
            chain.revision, chain.scenario_name = args.revision, "ROGUE"
            publisher.publish(chain)
            samples.clear()
        period = 1.0 / args.rate
        next_time = time.monotonic()
        for _ in range(args.count):
            spin_until(lambda: time.monotonic() >= next_time, period)
            next_time += period
            if args.kind == "chain":
                for sample in samples:
                    sample.chain_revision = args.revision
                    sample.position = [p + args.offset for p in sample.position]
                    sample_publisher.publish(sample)
                    published += 1
                samples.clear()
                continue
            last = seen[-1]
            out = JointState(name=list(last.name), position=[p + args.offset for p in last.position],
                             velocity=list(last.velocity))
            if args.stamp is None:
                out.header.stamp = last.header.stamp
            else:
                out.header.stamp.sec, out.header.stamp.nanosec = divmod(round(args.stamp * NANOSECONDS), NANOSECONDS)
            publisher.publish(out)
            published += 1
    finally:
        print(f"rogue: published {published}", flush=True)
        executor.shutdown()
        node.destroy_node()  # leaves the graph: the readers take their owners' messages again
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
