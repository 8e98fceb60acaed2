"""Planar serial arms with prismatic joints (RPR)."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_core.kinematics import ChainDefinitionError
from uvms_core.kinematics.subchains import planar_serial


def test_rpr_forward_kinematics_matches_the_closed_form() -> None:
    arm = planar_serial([1.0, 1.0, 0.5], kinds="RPR")
    rng = np.random.default_rng(7)
    for a, d, b in rng.uniform([-np.pi, -0.5, -np.pi], [np.pi, 0.8, np.pi], (20, 3)):
        pose = arm.end_pose(np.array([a, d, b]))
        expected = (2.0 + d) * np.array([np.cos(a), np.sin(a)]) + 0.5 * np.array([np.cos(a + b), np.sin(a + b)])
        np.testing.assert_allclose(pose[:2, 3], expected, atol=1e-12)
        assert np.arctan2(pose[1, 0], pose[0, 0]) == pytest.approx(np.arctan2(np.sin(a + b), np.cos(a + b)))


def test_prismatic_screw_is_a_pure_translation_along_the_link() -> None:
    arm = planar_serial([1.0, 1.0, 0.5], kinds="RPR")
    screws = arm.local_screws(np.array([0.3, 0.2, -0.4]))
    np.testing.assert_allclose(screws[1, :3], 0.0, atol=1e-15)
    np.testing.assert_allclose(screws[1, 3:5], [np.cos(0.3), np.sin(0.3)], atol=1e-12)


def test_kinds_must_match_the_links() -> None:
    with pytest.raises(ChainDefinitionError, match="one R or P per link"):
        planar_serial([1.0, 1.0], kinds="RRP")
    with pytest.raises(ChainDefinitionError, match="one R or P per link"):
        planar_serial([1.0, 1.0], kinds="RX")
