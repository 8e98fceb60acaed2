"""Review panels: round-off marked in words, vehicle variables named by their meaning."""

from __future__ import annotations

from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from uvms_core.scenario import resolve_scenario_file  # noqa: E402
from uvms_core.scene_builder import load_and_build  # noqa: E402
from uvms_mission.review.time_plots import ROUND_OFF, flatten_round_off, mark_round_off, variable_label  # noqa: E402

SCENARIO = resolve_scenario_file("package://uvms_core/scenarios/7.1.1.yaml")  # the installed uvms_core copy


@pytest.mark.parametrize(("values", "text"), [
    (np.array([4e-16, -9e-16, 0.0]), "below 1e-09 (round-off, max 9e-16) throughout"),
    (np.array([0.0, 0.0]), "0 throughout"),
    (np.array([0.0, np.nan]), "0 wherever recorded"),
])
def test_a_panel_of_round_off_says_so_instead_of_drawing_it(values: np.ndarray, text: str) -> None:
    figure, ax = plt.subplots()
    assert mark_round_off(ax, values)
    assert [t.get_text() for t in ax.texts] == [text]
    plt.close(figure)


@pytest.mark.parametrize("largest", [ROUND_OFF, 3e-6, 1.0])
def test_a_panel_with_signal_is_left_to_the_lines(largest: float) -> None:
    figure, ax = plt.subplots()
    assert not mark_round_off(ax, np.array([0.0, -largest]))
    assert len(ax.texts) == 0
    plt.close(figure)


@pytest.mark.parametrize("centre", [0.0, 3.14159, -12.0])
def test_values_that_differ_only_by_round_off_are_drawn_as_a_constant(centre: float) -> None:
    figure, ax = plt.subplots()
    noise = centre + np.array([0.0, 1e-15, -2e-15, np.nan])
    ax.plot(noise)
    assert flatten_round_off(ax, noise)
    low, high = ax.get_ylim()
    assert low < centre < high and high - low == pytest.approx(0.1 * max(abs(centre), 1.0))
    assert not flatten_round_off(ax, np.array([centre, centre + 2 * ROUND_OFF]))   # a spread worth drawing
    plt.close(figure)


def test_vehicle_variables_carry_their_meaning_and_arm_joints_their_name() -> None:
    built = load_and_build(str(SCENARIO))
    run = SimpleNamespace(built=built)
    assert [variable_label(run, n) for n in ("q_v1", "q_v2", "q_v3")] == ["q_v1 (x)", "q_v2 (y)", "q_v3 (yaw ψ)"]
    assert variable_label(run, "q_m1") == "q_m1"
    assert variable_label(run, "q_t1") == "q_t1"
    assert variable_label(SimpleNamespace(built=None), "q_v1") == "q_v1"
