"""The main job's process lifetime and output folder: no orphans after a SIGKILL, a stall's true tick count,
a read-only or full run folder (tmpfs mounts: the tests run as root, whom chmod does not stop), and outcomes
of runs that reach their end with faults."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable, Iterator

import pytest

from support.ros_env import SCENARIO_DIR
from support.suite_runs import RUN_SUITE, node_pid, recorded_joints, start_main_job, wait_for_recorded
from uvms_core.outcome import COMPLETED_WITH_FAULTS, EXIT_BAD_INPUT, EXIT_COMPLETED_WITH_FAULTS, EXIT_FAILED
from uvms_mission.bag import bag_info

pytestmark = pytest.mark.dds

NODES = [("uvms_mission", "recorder_node"), ("uvms_mission", "mission_node"), ("uvms_guidance", "guidance_node"),
         ("uvms_sim", "sim_node")]


def _running(pid: int) -> bool:
    """Whether ``pid`` is a live process (a zombie, dead but not yet reaped, is not)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"


def _kill(pids: list[int]) -> None:
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.fixture
def mount(tmp_path: Path) -> Iterator[Callable[[str], Path]]:
    """``mount(options)``: a tmpfs mounted with ``options`` on a new folder, unmounted at the end."""
    mounted: list[Path] = []

    def make(options: str) -> Path:
        point = tmp_path / f"mount{len(mounted)}"
        point.mkdir()
        result = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(point)],
                                capture_output=True, text=True)
        if result.returncode != 0:
            pytest.fail(f"this test mounts a tmpfs (needs root): {result.stderr.strip()}")
        mounted.append(point)
        return point

    yield make
    for point in reversed(mounted):
        subprocess.run(["umount", "-l", str(point)], check=False)


def _short(folder: Path, duration: float, extra: str = "") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    scenario = folder / "short.yaml"
    scenario.write_text(f"extends: {SCENARIO_DIR / '7.1.1.yaml'}\ntime: {{duration: {duration}}}\n{extra}")
    return scenario


def test_sigkill_of_the_main_job_takes_every_node_with_it(tmp_path: Path) -> None:
    job = start_main_job(tmp_path, "--no-review")
    deadline = time.monotonic() + 90
    pids = [node_pid(job, package, executable, deadline) for package, executable in NODES]
    try:
        assert all(pids), f"not every node started: {dict(zip(NODES, pids))}"
        assert wait_for_recorded(tmp_path / "bag" / "metadata.yaml", 1000, deadline), "no 1000 messages recorded"
        job.kill()
        job.communicate(timeout=30)
        time.sleep(5.0)  # the criterion: none left 5 s after the kill
        left = [(node, pid) for node, pid in zip(NODES, pids) if _running(pid)]
    finally:
        _kill([pid for pid in pids if pid])
    assert job.returncode == -signal.SIGKILL
    assert not left, f"nodes still running 5 s after SIGKILL of run_suite: {left}"
    readable = {t.name: t.message_count for t in bag_info(tmp_path / "bag").topics}
    assert readable["/uvms/joint_states"] > 0
    recovered = subprocess.run([sys.executable, "-m", "uvms_mission.bag", "recover", str(tmp_path / "bag")],
                               capture_output=True, text=True, timeout=60)
    assert recovered.returncode == 0, recovered.stdout + recovered.stderr
    assert bag_info(tmp_path / "bag").complete


def test_a_guidance_stalled_past_the_reference_timeout_leaves_the_recorded_ticks(tmp_path: Path) -> None:
    """SIGSTOP of guidance: the sim ends the run after its reference_timeout without its final report; the
    summary's ticks are the steps the bag recorded."""
    job = start_main_job(tmp_path, "--no-review")
    deadline = time.monotonic() + 90
    guidance = node_pid(job, "uvms_guidance", "guidance_node", deadline)
    try:
        assert guidance is not None, "guidance never started"
        assert wait_for_recorded(tmp_path / "bag" / "metadata.yaml", 1000, deadline), "no 1000 messages recorded"
        os.kill(guidance, signal.SIGSTOP)
        stdout, stderr = job.communicate(timeout=120)
    finally:
        if guidance is not None and _running(guidance):
            os.kill(guidance, signal.SIGCONT)
        if job.poll() is None:
            job.kill()
            job.communicate(timeout=30)
    assert job.returncode == EXIT_FAILED, stdout + stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["outcome"] == "uvms_sim/sim_node ended the run with exit code 3 (its /diagnostics say why)"
    steps = len(recorded_joints(tmp_path / "bag")) - 1
    assert summary["ticks"] == steps and steps > 0, (summary["ticks"], steps)
    assert summary["ticks_source"].startswith("recorded joint states")
    assert any(s["node"] == "uvms_sim" and "no reference stamped" in s["message"] for s in summary["error_statuses"])


@pytest.mark.parametrize("options", ["size=4m,ro", "size=256k"], ids=["read-only", "full"])
def test_a_run_folder_that_cannot_be_written_is_refused_at_start(tmp_path: Path, mount: Callable[[str], Path],
                                                                  options: str) -> None:
    """A read-only file system, and one with less room than the start probe (1 MiB): one line, exit 2, no
    node started (no bag)."""
    run = mount(options) / "run"
    result = subprocess.run([str(RUN_SUITE), "--scenario", str(_short(tmp_path / "s", 1.0)), "--output", str(run)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == EXIT_BAD_INPUT, result.stdout + result.stderr
    reason = "Read-only file system" if "ro" in options else "No space left on device"
    lines = result.stderr.strip().splitlines()
    assert lines == [f"run_suite: cannot write to the run folder {run}: {reason} (choose another --output)"], lines
    assert not (run / "bag").exists()


def test_a_disk_that_fills_mid_run_ends_the_run_with_one_line_and_a_recoverable_bag(
        tmp_path: Path, mount: Callable[[str], Path]) -> None:
    """The run folder's file system is filled once the run recorded 1000 messages: the recorder stops with
    one FATAL line, the run ends (exit 1), the summary goes to stderr (no room for summary.json), no traceback;
    with room again the bag recovers."""
    disk = mount("size=4m")
    run = disk / "run"
    job = start_main_job(run, "--no-review")
    try:
        assert wait_for_recorded(run / "bag" / "metadata.yaml", 1000, time.monotonic() + 90), "nothing recorded"
        with open(disk / "filler", "wb") as filler:
            try:
                while True:
                    filler.write(bytes(1 << 16))
                    filler.flush()
            except OSError:
                pass
        stdout, stderr = job.communicate(timeout=120)
    finally:
        if job.poll() is None:
            job.kill()
            job.communicate(timeout=30)
    output = stdout + stderr
    assert job.returncode == EXIT_FAILED, output
    assert "Traceback" not in output, output[-4000:]
    assert "node uvms_mission/recorder_node died mid-run (exit code 1)" in stdout
    assert "recording stopped: cannot write" in stderr and "No space left on device" in stderr
    assert f"run_suite: cannot write {run / 'summary.json'}: No space left on device" in stderr
    summary = json.loads(stderr[stderr.index("{", stderr.index("the summary, not written")):stderr.rindex("}") + 1])
    assert summary["bag_complete"] is False and summary["ticks"] > 0
    (disk / "filler").unlink()
    recovered = subprocess.run([sys.executable, "-m", "uvms_mission.bag", "recover", str(run / "bag")],
                               capture_output=True, text=True, timeout=60)
    room = subprocess.run(["du", "-ak", str(disk)], capture_output=True, text=True).stdout
    assert recovered.returncode == 0, recovered.stdout + recovered.stderr + room
    info = bag_info(run / "bag")
    assert info.complete and {t.name: t.message_count for t in info.topics}["/uvms/joint_states"] > 0


@pytest.mark.parametrize("extra, fault", [
    ("bounds: {task: 1.0e-9}\n", "max task error"),
    ("clik_gains: {q_t1: 1000.0, q_t2: 1000.0, q_t3: 10.0}\n", "ticks held"),  # K Δt = 10: Euler CLIK diverges
], ids=["task error beyond its bound", "held ticks"])
def test_a_run_that_reaches_its_end_with_faults_says_so(tmp_path: Path, extra: str, fault: str) -> None:
    run = tmp_path / "run"
    result = subprocess.run([str(RUN_SUITE), "--scenario", str(_short(tmp_path / "s", 1.0, extra)),
                             "--output", str(run), "--no-review"], capture_output=True, text=True, timeout=240)
    assert result.returncode == EXIT_COMPLETED_WITH_FAULTS, result.stdout[-3000:] + result.stderr[-3000:]
    summary = json.loads((run / "summary.json").read_text())
    assert summary["outcome"] == COMPLETED_WITH_FAULTS and not summary["ok"]
    assert any(fault in line for line in summary["faults"]), summary["faults"]
    assert f"outcome: {COMPLETED_WITH_FAULTS}" in result.stdout
    if fault == "ticks held":
        assert summary["held_ticks"] > 0 and summary["hold_episodes"]
