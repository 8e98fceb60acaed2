#!/usr/bin/env python3
"""Floor of the lockstep tick: a JointState around a ring of three Python nodes over DDS, in 3 processes or 1.

The suite's lockstep tick crosses three processes in series (sim → mission →
guidance → sim). This benchmark runs the same ring with callbacks that only
republish, so it measures what DDS and rclpy's EventsExecutor cost per tick
on this machine, without any planning work: the lower bound of the suite's
``bench_suite.py`` round trip. In the ``+ listener`` rows a fourth process
subscribes (raw, like the recorder) to the three ring topics, which adds
one reader to every publish. The ``1 process`` rows run the three members
in one process on one executor, as ``uvms_bringup suite_container`` runs the
suite's nodes (``run_suite --compose``).

    ./uvms shell
    python scripts/bench_dds_ring.py --repeat 5 --ticks 3000
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

RING = 3
STEP = 0.01  # s: the §7.1.1 guidance step, to express the floor as a real-time factor


def _qos():  # imported lazily so --help works without the ROS environment
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def _message():
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.name = [f"q_{i}" for i in range(9)]
    msg.position = [0.1] * 9
    msg.velocity = [0.0] * 9
    return msg


def member(index: int, ticks: int, readers: int) -> None:
    """One process of the ring: index 0 starts and times the ring, the others relay;
    index ``RING`` is the listener."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node(f"ring_{index}")
    qos, msg = _qos(), _message()
    executor = EventsExecutor()
    executor.add_node(node)
    publisher = node.create_publisher(JointState, f"/ring/t{index}", qos) if index < RING else None
    if index > 0:
        if publisher is None:
            for topic in range(RING):
                node.create_subscription(JointState, f"/ring/t{topic}", lambda data: None, qos, raw=True)
        else:
            node.create_subscription(JointState, f"/ring/t{index - 1}", lambda received: publisher.publish(msg), qos)
        try:
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
        except ExternalShutdownException:  # SIGTERM from the timing process: the run is over
            pass
        return
    count = [0]

    def on_return(received: JointState) -> None:
        count[0] += 1
        if count[0] < ticks:
            publisher.publish(msg)

    node.create_subscription(JointState, f"/ring/t{RING - 1}", on_return, qos)
    while publisher.get_subscription_count() < readers:
        executor.spin_once(timeout_sec=0.05)
    time.sleep(1.0)  # let every other reader match as well
    start = time.perf_counter()
    publisher.publish(msg)
    while count[0] < ticks:
        executor.spin_once(timeout_sec=1.0)
    print(f"{time.perf_counter() - start:.6f}", flush=True)
    rclpy.shutdown()


def in_process_ring(ticks: int, readers: int) -> None:
    """The whole ring in this process, its members on one EventsExecutor (as ``suite_container`` runs
    mission, guidance and sim); prints the wall time of ``ticks`` round trips."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState

    rclpy.init()
    qos, msg = _qos(), _message()
    executor = EventsExecutor()
    nodes = [rclpy.create_node(f"ring_{index}") for index in range(RING)]
    publishers = [node.create_publisher(JointState, f"/ring/t{index}", qos) for index, node in enumerate(nodes)]
    count = [0]

    def on_return(received: JointState) -> None:
        count[0] += 1
        if count[0] < ticks:
            publishers[0].publish(msg)

    def relay(index: int):
        return lambda received: publishers[index].publish(msg)

    for index, node in enumerate(nodes):
        node.create_subscription(JointState, f"/ring/t{(index - 1) % RING}",
                                 on_return if index == 0 else relay(index), qos)
        executor.add_node(node)
    while publishers[0].get_subscription_count() < readers:
        executor.spin_once(timeout_sec=0.05)
    time.sleep(1.0)
    start = time.perf_counter()
    publishers[0].publish(msg)
    while count[0] < ticks:
        executor.spin_once(timeout_sec=1.0)
    print(f"{time.perf_counter() - start:.6f}", flush=True)
    rclpy.shutdown()


def one_run(ticks: int, listener: bool, composed: bool) -> float:
    """Wall time (s) of ``ticks`` round trips of the ring (``composed``: its members in one process)."""
    script = os.path.abspath(__file__)
    others = [] if composed else [subprocess.Popen([sys.executable, script, "--member", str(i), "--ticks", str(ticks)])
                                  for i in range(1, RING)]
    if listener:
        others.append(subprocess.Popen([sys.executable, script, "--member", str(RING), "--ticks", str(ticks)]))
    try:
        out = subprocess.run([sys.executable, script, "--member", "-1" if composed else "0", "--ticks", str(ticks),
                              "--readers", str(2 if listener else 1)],
                             capture_output=True, text=True, timeout=120, check=True)
        return float(out.stdout.strip().splitlines()[-1])
    finally:
        for process in others:
            process.terminate()
        for process in others:
            process.wait(timeout=10)


def main() -> int:
    """Print the median ring time per tick: 3 processes or 1, with and without a listener."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--ticks", type=int, default=3000)
    parser.add_argument("--member", type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--readers", type=int, default=1, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.member == -1:
        in_process_ring(args.ticks, args.readers)
        return 0
    if args.member is not None:
        member(args.member, args.ticks, args.readers)
        return 0
    rows = [(composed, listener) for composed in (False, True) for listener in (False, True)]
    times: dict[tuple[bool, bool], list[float]] = {row: [] for row in rows}
    for _ in range(args.repeat):  # rows interleaved: a busy spell of the machine does not fall on one row
        for composed, listener in rows:
            times[composed, listener].append(one_run(args.ticks, listener, composed))
    print(f"{'ring':26} {'runs':>4} {'per tick (ms)':>14} {'RTF at 10 ms':>13} {'vs first':>9}")
    first = statistics.median(times[rows[0]]) / args.ticks
    for composed, listener in rows:
        per_tick = statistics.median(times[composed, listener]) / args.ticks
        label = ("1 process" if composed else "3 processes") + (" + listener" if listener else "")
        print(f"{label:26} {args.repeat:>4} {1e3 * per_tick:>14.3f} {STEP / per_tick:>13.1f} {first / per_tick:>8.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
