"""Fixtures of the node tests that build suite nodes in the test's own process."""

from __future__ import annotations

from typing import Iterator

import pytest
import rclpy

from support.ros_env import require_built_workspace


@pytest.fixture
def ros() -> Iterator[None]:
    """rclpy's default context, which the suite's nodes are built in, for one test."""
    require_built_workspace()
    rclpy.init()
    yield
    rclpy.try_shutdown()
