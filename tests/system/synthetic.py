"""Synthetic recorded runs for the review tests: a §7.1.1-like planar scene with a known trajectory.

The vehicle drives along x at 0.2 m/s until 1.5 s and the three arm joints
follow sinusoids; ``/uvms/joint_states`` holds these hardware joints only, as
the sim publishes them. The desired task is the arm's end-effector pose
(closed-form planar forward kinematics, Listing 3 dimensions) plus a known
offset. The reference stamped ``t_k`` is for ``t_{k+1}``, as guidance's is:
the hardware joints of ``t_{k+1}`` plus 1 mm (mrad) and the task chain at the
end-effector pose of ``t_{k+1}`` plus a small known closure defect. The
operating state goes stationary → mobile at 1.5 s → stationary at 2.5 s and the
arm's first joint velocity steps by ``jump`` at the first switch. The run ends
with the sim's OK "run complete" diagnostic carrying ``real_time_factor``.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from uvms_msgs.msg import ActiveChain, GuidanceStatus, OperatingState, SystemOperatingState

from uvms_mission import bag

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios" / "7.1.1.yaml"
STREAM = bag.QosProfileRecord("keep_last", 10, "reliable", "volatile")
LATCHED = bag.QosProfileRecord("keep_last", 1, "reliable", "transient_local")
TOPICS = {
    "/uvms/joint_states": ("sensor_msgs/msg/JointState", STREAM),
    "/uvms/reference_joint_states": ("sensor_msgs/msg/JointState", STREAM),
    "/uvms/task_reference": ("sensor_msgs/msg/JointState", STREAM),
    "/uvms/guidance_status": ("uvms_msgs/msg/GuidanceStatus", STREAM),
    "/uvms/active_chain": ("uvms_msgs/msg/ActiveChain", LATCHED),
    "/uvms/operating_state": ("uvms_msgs/msg/OperatingState", LATCHED),
    "/clock": ("rosgraph_msgs/msg/Clock", STREAM),
    "/diagnostics": ("diagnostic_msgs/msg/DiagnosticArray", STREAM),
}
VEHICLE = ["q_v1", "q_v2", "q_v3"]
ARM = ["q_m1", "q_m2", "q_m3"]
TASK = ["q_t1", "q_t2", "q_t3"]
HARDWARE = VEHICLE + ARM
NAMES = VEHICLE + ARM + TASK
ARM_INITIAL = np.array([-0.17453293, 2.09439510, -0.34906585])
LENGTHS = (2.0, 2.0, 2.15)
MOUNT_X = 2.65
STEP = 0.01
SWITCH_TIMES = (1.5, 2.5)
STATES = ((0.0, SystemOperatingState.STATIONARY), (1.5, SystemOperatingState.MOBILE),
          (2.5, SystemOperatingState.STATIONARY))
WALL_START = 1_800_000_000.0


@dataclass(frozen=True)
class RunSpec:
    """Knobs of a synthetic run."""

    ticks: int = 300
    jump: float = 0.5              # step of q_m1's velocity at the first switch (rad/s)
    task_offset: float = 0.01      # amplitude of desired − actual on q_t1 (m)
    real_time_factor: float = 2.0  # reported by the final diagnostic (and the pace of the log times)


def planar_end_effector(vehicle: np.ndarray, arm: np.ndarray) -> np.ndarray:
    """(x, y, ψ) of the arm's end effector: vehicle PPR, mount x = 2.65 m, RRR links 2.0, 2.0, 2.15 m."""
    x, y, heading = vehicle
    x, y = x + MOUNT_X * np.cos(heading), y + MOUNT_X * np.sin(heading)
    angle = heading
    for length, joint in zip(LENGTHS, arm):
        angle += joint
        x, y = x + length * np.cos(angle), y + length * np.sin(angle)
    return np.array([x, y, angle])


def trajectory(t: float, spec: RunSpec) -> dict[str, np.ndarray]:
    """Positions and velocities of every variable, and the desired task, at sim time ``t``."""
    moving = t < SWITCH_TIMES[0]
    vehicle = np.array([0.2 * min(t, SWITCH_TIMES[0]), 0.0, 0.0])
    vehicle_velocity = np.array([0.2 if moving else 0.0, 0.0, 0.0])
    arm = ARM_INITIAL + np.array([0.1 * np.sin(t), 0.2 * np.sin(0.5 * t), -0.1 * np.sin(t)])
    arm_velocity = np.array([0.1 * np.cos(t) + (0.0 if moving else spec.jump), 0.1 * np.cos(0.5 * t), -0.1 * np.cos(t)])
    pose = planar_end_effector(vehicle, arm)
    return {
        "positions": np.concatenate([vehicle, arm]),
        "velocities": np.concatenate([vehicle_velocity, arm_velocity]),
        "reference_task": pose + np.array([0.001 * np.sin(3 * t), 0.0, 0.0005]),   # closure defect of q_r
        "desired_vehicle": vehicle + 0.002,
        "desired_task": pose + np.array([spec.task_offset * np.sin(2 * t), -0.005, 0.0]),
    }


def _time(seconds: float) -> Time:
    sec = int(np.floor(seconds + 1e-12))
    return Time(sec=sec, nanosec=int(round((seconds - sec) * 1e9)) % 1_000_000_000)


def _joint_state(t: float, names: list[str], positions: np.ndarray, velocities: np.ndarray) -> JointState:
    message = JointState(name=names, position=[float(v) for v in positions], velocity=[float(v) for v in velocities])
    message.header.stamp = _time(t)
    return message


def _operating_state(t: float, state: int) -> OperatingState:
    message = OperatingState(systems=[SystemOperatingState(system="uvms1", state=state, since=_time(t))])
    message.header.stamp = _time(t)
    return message


def write_run(folder: Path, spec: RunSpec = RunSpec(), chunk_size: int = 16 * 1024) -> Path:
    """Write a synthetic run's bag into ``folder/bag`` and return the run folder."""
    bag_folder = folder / "bag"
    with bag.create_bag(bag_folder, chunk_size=chunk_size) as writer:
        for topic, (type_name, qos) in TOPICS.items():
            writer.add_topic(topic, type_name, [qos])

        def write(topic: str, message: object, t: float) -> None:
            log = WALL_START + t / spec.real_time_factor
            writer.write(topic, serialize_message(message), int(round(log * 1e9)))

        chain = ActiveChain(variable_names=NAMES, subchain_of_variable=["v1"] * 3 + ["m1"] * 3 + ["t"] * 3,
                            subchain_names=["v1", "m1", "t"], screw_system_dimension=3)
        write("/uvms/active_chain", chain, 0.0)
        states = list(STATES)
        for k in range(spec.ticks):
            t = k * STEP
            while states and states[0][0] <= t + 1e-9:
                write("/uvms/operating_state", _operating_state(states[0][0], states[0][1]), t)
                states.pop(0)
            sample, following = trajectory(t, spec), trajectory(t + STEP, spec)
            write("/clock", Clock(clock=_time(t)), t)
            write("/uvms/joint_states", _joint_state(t, HARDWARE, sample["positions"], sample["velocities"]), t)
            write("/uvms/reference_joint_states",
                  _joint_state(t, NAMES, np.concatenate([following["positions"] + 0.001, following["reference_task"]]),
                               np.concatenate([following["velocities"], np.zeros(3)])), t)
            stationary = not (SWITCH_TIMES[0] <= t < SWITCH_TIMES[1])
            names = (VEHICLE if stationary else []) + TASK
            desired = np.concatenate([sample["desired_vehicle"], sample["desired_task"]]) if stationary \
                else sample["desired_task"]
            write("/uvms/task_reference", _joint_state(t, names, desired, np.zeros(len(names))), t)
            status = GuidanceStatus(solve_time=0.001 + 0.0005 * ((k * 7) % 11) / 10, condition_number=10.0 + 0.01 * k,
                                    closure_residual=1e-6 * (k % 5 + 1), task_error=0.01, rank=6)
            status.header.stamp = _time(t)
            write("/uvms/guidance_status", status, t)
        end = spec.ticks * STEP
        write("/diagnostics", run_complete(end, end / spec.real_time_factor, spec.real_time_factor), end)
    return folder


def run_complete(sim_time: float, wall_time: float, factor: float) -> DiagnosticArray:
    """The sim's final OK diagnostic (the key-values its ``run complete`` status carries)."""
    values = {"ticks": "0", "sim_time": f"{sim_time:.9g}", "wall_time": f"{wall_time:.6f}",
              "real_time_factor": f"{factor:.6g}", "locked_joints": ""}
    status = DiagnosticStatus(level=DiagnosticStatus.OK, name="uvms_sim: plant", message="run complete",
                              values=[KeyValue(key=k, value=v) for k, v in values.items()])
    return DiagnosticArray(status=[status])


def truncate(source: Path, destination: Path, fraction: float) -> Path:
    """Copy a run folder and cut its MCAP file to ``fraction`` of its size (a killed recorder)."""
    shutil.copytree(source, destination)
    mcap = next((destination / "bag").glob("*.mcap"))
    size = mcap.stat().st_size
    with open(mcap, "r+b") as file:
        file.truncate(int(size * fraction))
    return destination


def write_scenario_run(folder: Path, scenario: Path, duration: float | None = None) -> Path:
    """A run of any scenario: the arms sway about the initial configuration, vehicles hold, and the
    reference (stamped one step early, as guidance's) holds the configuration closed at every tick.

    ``/uvms/joint_states`` holds the hardware joints; sim time runs the scenario's step over ``duration``
    (default: the scenario's). The desired primary variables are the closed ones plus 1 mm (mrad).
    """
    from uvms_core.scenario import load_scenario
    from uvms_core.scene_builder import build_scene

    built = build_scene(load_scenario(scenario))
    spec, scene = built.scenario.spec, built.scene
    names = built.variables
    virtual = {v for c in built.scenario.chains if c.virtual for v in c.spec.variables}
    hardware = [k for k, n in enumerate(names) if n not in virtual]
    arms = np.array([scene.chain(built.scene_name[n].split(".")[0]).role.value == "arm" for n in names])
    primary = [n for n in names if n in spec.primary]
    start = scene.positions.copy()
    step = spec.time.step
    ticks = int(round((duration or spec.time.duration) / step))
    with bag.create_bag(folder / "bag") as writer:
        for topic, (type_name, qos) in TOPICS.items():
            writer.add_topic(topic, type_name, [qos])

        def write(topic: str, message: object, t: float) -> None:
            writer.write(topic, serialize_message(message), int(round((WALL_START + t) * 1e9)))

        write("/uvms/operating_state", _operating_state(0.0, SystemOperatingState.STATIONARY), 0.0)
        previous = start
        for k in range(ticks):
            t = k * step
            q = start + arms * 0.05 * np.sin(2 * np.pi * t / (ticks * step))
            scene.set_positions(q)
            scene.close_virtual_chains()
            q = scene.positions.copy()
            velocity = (q - previous) / step
            previous = q
            write("/clock", Clock(clock=_time(t)), t)
            write("/uvms/joint_states",
                  _joint_state(t, [names[i] for i in hardware], q[hardware], velocity[hardware]), t)
            if k > 0:
                write("/uvms/reference_joint_states", _joint_state(t - step, names, q, velocity), t)
            desired = [q[names.index(n)] + 1e-3 for n in primary]
            write("/uvms/task_reference", _joint_state(t, primary, np.array(desired), np.zeros(len(primary))), t)
            status = GuidanceStatus(solve_time=0.002, condition_number=20.0, closure_residual=1e-9)
            status.header.stamp = _time(t)
            write("/uvms/guidance_status", status, t)
    return folder
