#!/usr/bin/env python3
"""Benchmark of the realtime chain: guidance loop jitter at 200 Hz and 500 Hz against the fake controller.

Per rate R and run: the BlueROV2 + 5-function-arm scenario with its step set to 1/R, mission and guidance
(``mode: realtime``, ``rate: R``, ``stale_timeout: 1.5/R``) with the bridge and the fake controller
(odometry 50 Hz + 20 ms, joint states 100 Hz + 5 ms, noise), recorded by a probe
(:func:`uvms_bridge.realtime_run.run_realtime`). Figures, each the median over ``--repeat`` runs:

- guidance tick period p50/p99 (ms): intervals between the publications (DDS source timestamps) of
  successive ``/uvms/reference_joint_states`` that reach the probe in the steady window (0.5 s after
  the first tick until the feedback is cut): the publisher's period, not the probe's, whose thread
  takes samples late when several streams arrive at once;
- bridge tick period p50/p99 (ms): the same for ``/uvms/joint_states`` (the clock of the run);
- achieved rate (guidance outputs per second), held share of ticks, real-time factor (task time / wall);
- commands to the fake controller at most ``--command-rate`` Hz (100, the bridge's ``command_rate``);
- hold latency: from guidance's last q_a to its first FLAG_HOLD | FLAG_STALE_INPUT status, in ticks,
  after the fake controller's feedback is cut.

The floor, measured in the same run (one floor run before each suite run): a bare rclpy timer at the
same rate in its own process (``EventsExecutor``, the suite's DDS profile), publishing a 12-joint
JointState each period, recorded by the same kind of probe (a node on a SingleThreadedExecutor in
this process, the suite's live-stream QoS, periods from source timestamps) over a steady window of the
same length. Its period
p50/p99 and achieved rate are printed next to guidance's, with the differences (suite − floor).

Run in ``./uvms shell`` (or after ``source scripts/env.sh``)::

    python scripts/bench_realtime.py --repeat 3

A short run: ``--repeat 2 --steady 2``. ``--layouts separate composed`` runs mission, guidance and bridge
as three processes and in one (``uvms_bringup realtime_container``), interleaved, against the same floor.

Not a test: the figures depend on the machine and its load, nothing is asserted.
"""

from __future__ import annotations

import argparse
import math
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from uvms_bridge.realtime_run import (
    FLAG_HOLD,
    FLAG_STALE_INPUT,
    listening_probe,
    run_realtime,
    sent_seconds,
    share,
    stop_process,
)
from uvms_ros.node_support import freeze_startup_heap

SCENARIO = Path(share("uvms_bridge", "scenarios/bluerov2_5fn_arm.yaml"))
PARAMS = share("uvms_bridge", "config/bluerov2_5fn_arm.yaml")
FLOOR_TOPIC = "/bench_floor/joint_states"
FLOOR_JOINTS = 12  # joints of the floor's JointState (a 6-DOF vehicle and a 6-joint arm)
LAYOUTS = ("separate", "composed")


def scenario_at(rate: float, folder: Path) -> str:
    """A scenario extending the BlueROV2 one with step 1/rate (s)."""
    path = folder / f"bluerov2_{int(rate)}hz.yaml"
    path.write_text(f"version: 1\nextends: {SCENARIO}\nname: \"BlueROV2 + 5-function arm at {rate:g} Hz\"\n"
                    f"time: {{step: {1.0 / rate!r}, duration: 8.0, integrator: euler}}\n", encoding="utf-8")
    return str(path)


def one_run(rate: float, scenario: str, steady: float, sequenced: bool, command_rate: float,
            layout: str) -> dict[str, float]:
    """Figures of one run (periods in ms, latency in ticks); ``layout`` ``composed``: mission, guidance and
    bridge in one process (``uvms_bringup realtime_container``), else three."""
    record = run_realtime(scenario, PARAMS, rate, 1.5 / rate, steady + 1.1, stop_feedback_after=steady + 0.5,
                          sequenced=sequenced, bridge_parameters={"command_rate": float(command_rate)},
                          composed=layout == "composed")
    bad = {name: code for name, code in record.return_codes.items() if code != 0}
    if not record.actual or bad:
        raise RuntimeError(f"run at {rate} Hz failed: exit codes {bad}, {len(record.actual)} q_a received\n"
                           + "\n".join(f"--- {n}\n{o[-1500:]}" for n, o in record.outputs.items()))
    start, end = record.actual[0].arrival + 0.5, record.stop_time
    guidance = record.periods(record.references, start, end) * 1e3
    bridge = record.periods(record.actual, start, end) * 1e3
    window = [s for s in record.statuses if start <= s.arrival <= end]
    actual = [a for a in record.actual if start <= a.arrival <= end]
    inputs = record.guidance_input or record.actual
    last_input = max(a.arrival for a in inputs)
    hold = record.first_hold_after(last_input, FLAG_HOLD | FLAG_STALE_INPUT)
    return {
        "guidance_p50": float(np.percentile(guidance, 50)), "guidance_p99": float(np.percentile(guidance, 99)),
        "bridge_p50": float(np.percentile(bridge, 50)), "bridge_p99": float(np.percentile(bridge, 99)),
        "rate": len(window) / (end - start),
        "held": sum(1 for s in window if s.flags & FLAG_HOLD) / max(1, len(window)),
        "rtf": (actual[-1].stamp_ns - actual[0].stamp_ns) / 1e9 / (actual[-1].arrival - actual[0].arrival),
        "task_error_mm": 1e3 * max((s.task_error for s in window if not s.flags & FLAG_HOLD), default=float("nan")),
        "hold_ticks": (hold.arrival - last_input) * rate if hold else float("nan"),
    }


def floor_publisher(rate: float) -> int:
    """The floor process: a bare rclpy timer at ``rate`` Hz on an EventsExecutor publishing a JointState."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState

    from uvms_ros import topics
    from uvms_ros.node_support import use_suite_dds_profile

    use_suite_dds_profile()
    rclpy.init()
    node = rclpy.create_node("bench_floor_timer")
    publisher = node.create_publisher(JointState, FLOOR_TOPIC, topics.stream_qos())
    msg = JointState(name=[f"j{i}" for i in range(FLOOR_JOINTS)], position=[0.0] * FLOOR_JOINTS,
                     velocity=[0.0] * FLOOR_JOINTS)

    def tick() -> None:
        msg.header.stamp = node.get_clock().now().to_msg()
        publisher.publish(msg)

    node.create_timer(1.0 / rate, tick)
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def floor_run(rate: float, steady: float, startup_timeout: float = 30.0) -> dict[str, float]:
    """Figures of one floor run: period p50/p99 (ms) and achieved rate (Hz) over ``steady`` s, from 0.5 s
    after the first message."""
    from sensor_msgs.msg import JointState

    from uvms_ros import topics
    from uvms_ros.authority import with_message_info

    arrivals: list[float] = []
    sent: list[float] = []

    def on_message(_msg: JointState, info: dict) -> None:
        arrivals.append(time.monotonic())
        sent.append(sent_seconds(info))

    def subscribe(probe) -> None:
        probe.create_subscription(JointState, FLOOR_TOPIC, with_message_info(on_message), topics.live_stream_qos())

    with listening_probe("bench_floor_probe", subscribe):
        process = subprocess.Popen([sys.executable, __file__, "--floor-publisher", str(rate)],
                                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            deadline = time.monotonic() + startup_timeout
            while not arrivals and time.monotonic() < deadline and process.poll() is None:
                time.sleep(0.02)
            if not arrivals:
                raise RuntimeError(f"floor publisher at {rate} Hz sent nothing (exit code {process.poll()})")
            start = arrivals[0] + 0.5
            end = start + steady
            time.sleep(max(0.0, end + 0.1 - time.monotonic()))
        finally:
            process.send_signal(signal.SIGINT)
            stop_process(process)
    window = np.array([t for a, t in zip(arrivals, sent) if start <= a <= end])
    periods = np.diff(window) * 1e3
    return {"floor_p50": float(np.percentile(periods, 50)), "floor_p99": float(np.percentile(periods, 99)),
            "floor_rate": len(window) / (end - start)}


def median_of_finite(values: list[float]) -> float:
    """The median of the finite values (NaN when there are none: e.g. no stale hold seen in any run)."""
    finite = [v for v in values if math.isfinite(v)]
    return statistics.median(finite) if finite else math.nan


def main(argv: list[str] | None = None) -> int:
    """Time the realtime chain at every rate given and print the median table; 0 on success."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rates", type=float, nargs="+", default=[200.0, 500.0], help="guidance rates (Hz)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per rate (median reported)")
    parser.add_argument("--steady", type=float, default=4.0, help="s of steady running per run")
    parser.add_argument("--command-rate", type=float, default=100.0,
                        help="the bridge's command_rate (Hz; 0: a command round per reference)")
    parser.add_argument("--unsequenced", action="store_true",
                        help="guidance reads /uvms/joint_states directly (no bridge sequencing)")
    parser.add_argument("--layouts", nargs="+", choices=LAYOUTS, default=["separate"],
                        help="separate: mission, guidance and bridge as three processes; composed: in one "
                             "(uvms_bringup realtime_container); runs of the layouts interleaved")
    parser.add_argument("--floor-publisher", type=float, metavar="RATE", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.floor_publisher is not None:
        return floor_publisher(args.floor_publisher)
    freeze_startup_heap()  # the probes' thread runs in this process: no full-heap collection pauses it
    print(f"realtime chain: mission + guidance (realtime) + bridge + fake controller; median of {args.repeat} "
          f"run(s), {args.steady:g} s steady each, {'un' if args.unsequenced else ''}sequenced guidance input, "
          f"command_rate {args.command_rate:g} Hz")
    print("| rate Hz | layout | guidance period p50 / p99 ms | bridge period p50 / p99 ms | achieved Hz | held "
          "| RTF | max task error mm | stale hold after (ticks) |")
    print("|---|---|---|---|---|---|---|---|---|")
    medians: dict[tuple[float, str], dict[str, float]] = {}
    floors: dict[float, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as folder:
        for rate in args.rates:
            scenario = scenario_at(rate, Path(folder))
            floor_runs, runs = [], {layout: [] for layout in args.layouts}
            for _ in range(args.repeat):
                floor_runs.append(floor_run(rate, args.steady))
                for layout in args.layouts:
                    runs[layout].append(one_run(rate, scenario, args.steady, not args.unsequenced,
                                                args.command_rate, layout))
            floors[rate] = {key: median_of_finite([r[key] for r in floor_runs]) for key in floor_runs[0]}
            for layout, layout_runs in runs.items():
                m = medians[rate, layout] = {key: median_of_finite([r[key] for r in layout_runs])
                                             for key in layout_runs[0]}
                print(f"| {rate:g} | {layout} | {m['guidance_p50']:.2f} / {m['guidance_p99']:.2f} | "
                      f"{m['bridge_p50']:.2f} / {m['bridge_p99']:.2f} | {m['rate']:.0f} | {100 * m['held']:.1f} % | "
                      f"{m['rtf']:.2f} | {m['task_error_mm']:.2f} | {m['hold_ticks']:.2f} |", flush=True)
    print(f"\nfloor: a bare rclpy timer (EventsExecutor) publishing a {FLOOR_JOINTS}-joint JointState at the same "
          f"rate, one floor run before each round of suite runs; medians of {args.repeat} run(s); difference = "
          "suite − floor")
    print("| rate Hz | layout | floor period p50 / p99 ms | guidance period p50 / p99 ms | difference p50 / p99 ms "
          "| floor achieved Hz | guidance achieved Hz | difference Hz |")
    print("|---|---|---|---|---|---|---|---|")
    for (rate, layout), m in medians.items():
        f = floors[rate]
        print(f"| {rate:g} | {layout} | {f['floor_p50']:.2f} / {f['floor_p99']:.2f} | {m['guidance_p50']:.2f} / "
              f"{m['guidance_p99']:.2f} | {m['guidance_p50'] - f['floor_p50']:+.2f} / "
              f"{m['guidance_p99'] - f['floor_p99']:+.2f} | {f['floor_rate']:.0f} | {m['rate']:.0f} | "
              f"{m['rate'] - f['floor_rate']:+.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
