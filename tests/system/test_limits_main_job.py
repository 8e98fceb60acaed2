"""The main job refuses every scenario-file probe of issue 23 before any node starts: exit 2, one line
naming the file, the key and the limit, no traceback, and a peak RSS of the checking process (run_suite,
measured by resource.getrusage(RUSAGE_CHILDREN) of a process whose only child it is) under 300 MB."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any, Callable

import pytest
import yaml

from support.ros_env import INSTALL, SCENARIO_DIR, installed_node_command, require_built_workspace

PEAK_RSS_BOUND_KB = 300 * 1024  # ru_maxrss is in KiB on Linux
# Runs one command as its only child and writes the child's exit code, stderr and peak RSS (KiB) as JSON.
MEASURE = """
import json, resource, subprocess, sys
result = subprocess.run(sys.argv[2:], capture_output=True, text=True, timeout=120)
with open(sys.argv[1], "w") as out:
    json.dump({"code": result.returncode, "stdout": result.stdout, "stderr": result.stderr,
               "maxrss_kb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}, out)
"""


def _document(name: str = "7.1.1.yaml") -> dict[str, Any]:
    return yaml.safe_load((SCENARIO_DIR / name).read_text())


def _edited(edit: Callable[[dict[str, Any]], None], name: str = "7.1.1.yaml") -> Callable[[Path], str]:
    def write(folder: Path) -> str:
        data = _document(name)
        edit(data)
        return yaml.safe_dump(data)
    return write


def _alias_bomb(folder: Path) -> str:
    """The 7.1.1 scenario with a 9-level alias bomb of 9 aliases per level (9**9 leaves) appended."""
    lines = ["l0: &l0 [" + ", ".join(['"lol"'] * 9) + "]"]
    lines += [f"l{n}: &l{n} [" + ", ".join([f"*l{n - 1}"] * 9) + "]" for n in range(1, 9)]
    return (SCENARIO_DIR / "7.1.1.yaml").read_text() + "\n".join(lines) + "\n"


def _urdf_arm(file: str) -> Callable[[Path], str]:
    """The stationary UR5 scenario with its arm read from the URDF ``file`` (written when ``big.urdf``)."""
    def write(folder: Path) -> str:
        if file == "big.urdf":
            links = "".join(f'<link name="l{i}"/>' for i in range(501))
            joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
                             f'<axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
                             for i in range(500))
            (folder / file).write_text(f'<robot name="probe">{links}{joints}</robot>')
        data = _document("3d-ur5-stationary.yaml")
        arm = data["chains"][1]
        del arm["library"]
        arm.update(type="urdf", params={"file": file, "base_link": "l0", "tip_link": "l6"})
        return yaml.safe_dump(data)
    return write


PROBES: dict[str, tuple[Callable[[Path], str], str, str]] = {  # probe → (scenario text, key, limit text)
    "alias bomb": (_alias_bomb, "<document>", "MAX_YAML_NODES"),
    "duration 1e6": (_edited(lambda d: d["time"].update(duration=1.0e6)), "time.duration", "MAX_DURATION"),
    "step 1e-9": (_edited(lambda d: d["time"].update(step=1.0e-9)), "time.step", "MAX_TICKS"),
    "duration 1e300": (_edited(lambda d: d["time"].update(duration=1.0e300)), "time.duration", "MAX_DURATION"),
    "500-joint URDF": (_urdf_arm("big.urdf"), "chains[1].params.file", "500 joints, beyond the limit of 128"),
    "extends /dev/zero": (lambda folder: "extends: /dev/zero\n", "extends", "not a regular file"),
    "URDF /dev/zero": (_urdf_arm("/dev/zero"), "chains[1].params.file", "not a regular file (a character device)"),
    "URDF /etc": (_urdf_arm("/etc"), "chains[1].params.file", "not a regular file (a directory)"),
    "package:// traversal": (_urdf_arm("package://uvms_guidance/../../../../etc/passwd"), "chains[1].params.file",
                             "inside the package's share folder"),
    "plant file /dev/zero": (_edited(lambda d: d.update(plant={"model": "dynamic", "file": "/dev/zero"})),
                             "plant.file", "not a regular file (a character device)"),
    "CLIK gain 1e300": (_edited(lambda d: d["clik_gains"].update(q_t1=1.0e300)), "clik_gains.q_t1",
                        "MAX_CLIK_GAIN"),
    "mount 1e300": (_edited(lambda d: d["chains"][1]["mount"].update(x=1.0e300)), "chains[1].mount.x",
                    "MAX_COORDINATE"),
    "task positions 1e300": (_edited(lambda d: d["task"]["q_t1"].update(positions=[0.0, 1.0e300, 0.0, 2.2, 0.0])),
                             "task.q_t1.positions[1]", "MAX_COORDINATE"),
}


@pytest.mark.parametrize("probe", PROBES)
def test_run_suite_refuses_the_probe_before_any_node_starts(tmp_path: Path, probe: str) -> None:
    require_built_workspace()
    write, key, limit = PROBES[probe]
    scenario = tmp_path / "probe.yaml"
    scenario.write_text(write(tmp_path))
    run = tmp_path / "run"
    executable = INSTALL / "uvms_bringup" / "lib" / "uvms_bringup" / "run_suite"
    measured = tmp_path / "measured.json"
    subprocess.run([sys.executable, "-c", MEASURE, str(measured), str(executable), "--scenario", str(scenario),
                    "--output", str(run)], check=True, timeout=150)
    result = json.loads(measured.read_text())
    stderr = result["stderr"].strip()
    assert result["code"] == 2, result
    assert "Traceback" not in stderr and len(stderr.splitlines()) == 1, stderr
    assert stderr.startswith(f"run_suite: {scenario}") and f": {key}: " in stderr and limit in stderr, stderr
    assert not run.exists() and "run folder" not in result["stdout"]  # no node was started, nothing recorded
    assert result["maxrss_kb"] < PEAK_RSS_BOUND_KB, f"peak RSS {result['maxrss_kb'] / 1024:.0f} MiB"


@pytest.mark.dds
@pytest.mark.parametrize(("package", "executable", "params"), [
    ("uvms_mission", "mission_node", "mission.yaml"), ("uvms_guidance", "guidance_node", "guidance.yaml"),
    ("uvms_sim", "sim_node", "sim.yaml")])
def test_each_node_applies_the_same_checks_at_its_start(tmp_path: Path, package: str, executable: str,
                                                        params: str) -> None:
    """A node started on its own with a probe (here the 500-joint URDF arm) refuses it as run_suite does:
    a one-line fatal log and exit code 2, before Pinocchio builds the arm."""
    require_built_workspace()
    scenario = tmp_path / "probe.yaml"
    scenario.write_text(_urdf_arm("big.urdf")(tmp_path))
    result = subprocess.run(installed_node_command(package, executable, params, f"scenario:={scenario}"),
                            capture_output=True, text=True, timeout=60)
    output = result.stdout + result.stderr
    assert result.returncode == 2, output
    fatal = [line for line in output.splitlines() if "FATAL" in line]
    assert len(fatal) == 1 and "chains[1].params.file" in fatal[0] and "MAX_URDF_JOINTS" in fatal[0], output
    assert "Traceback" not in output
