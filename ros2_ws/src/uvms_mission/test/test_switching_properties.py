"""Property-based test of the switching guard (hypothesis): a crossing is never silent.

Random variants of the §7.1.2b hybrid scene (entry and exit thresholds, the
protected value, the turn's size and duration, the ramp's target, below the
protected value too, and duration, the handover's acceleration bound, both
switching modes) run in the library. Whatever the
variant, either the elbow q_m2 stays above the protected value at every tick
(read from the run's joints), or the run reports a crossing
(:attr:`MissionHistory.crossings`). Examples are derandomised, so a CI run is
the same every time.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from uvms_core.scenario import parse_scenario, resolve_scenario_file
from uvms_mission.mission_run import run_mission
from variants import elbow_guard_variant

SCENARIOS = resolve_scenario_file("package://uvms_core/scenarios")  # the installed uvms_core scenarios
LIBRARY = [resolve_scenario_file("package://uvms_core/chains")]
PROFILE = settings(max_examples=40, derandomize=True, deadline=None, database=None,
                   suppress_health_check=[HealthCheck.too_slow])


@PROFILE
@given(enter=st.floats(0.05, 0.3), leave=st.floats(0.5, 0.75), protect_share=st.floats(0.0, 0.95),
       turn=st.floats(0.7, 0.95), turn_time=st.floats(7.0, 9.5), target=st.floats(-0.2, 0.9),
       ramp_time=st.floats(0.4, 2.0),
       acceleration=st.floats(2.0, 60.0), switching=st.sampled_from(["smooth", "abrupt"]))
def test_a_crossing_is_never_silent(enter: float, leave: float, protect_share: float, turn: float,
                                    turn_time: float, target: float, ramp_time: float, acceleration: float,
                                    switching: str) -> None:
    protect = protect_share * enter
    task = (f"time: {{step: 0.01, duration: 10.0, integrator: euler}}\ntask:\n  q_v3: {{generator: linear_poly, "
            f"times: [0.0, {turn_time}, 10.0], positions: [0.0, {turn}, {turn}]}}")
    text = elbow_guard_variant(enter=enter, leave=leave, target=target, ramp_time=ramp_time, protect=protect,
                               acceleration=acceleration, head=task)
    scenario = parse_scenario(text, str(SCENARIOS / "variant.yaml"), LIBRARY)
    history = run_mission(scenario, switching)  # type: ignore[arg-type]
    crossed = bool(np.any(history.column("q_m2") <= protect))
    event(f"{switching}: {'crossed and reported' if crossed else 'clear'}")
    if crossed:
        assert history.crossings, "q_m2 reached the protected value and nothing reported it"
    else:
        assert not any("measured" in line for _, line in history.crossings)
