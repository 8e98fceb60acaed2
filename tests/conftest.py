"""Settings every test of the session shares."""

from __future__ import annotations

import os

# Tests that start ROS 2 processes talk on a DDS domain of this session, never on domain 0 (the default of
# every ROS 2 process on the host, a robot's included), so two test sessions or a live system cannot cross.
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
