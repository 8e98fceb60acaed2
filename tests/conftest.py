"""Settings every test of the session shares."""

from __future__ import annotations

from uvms_ros.domains import session_domain

# Tests that start ROS 2 processes talk on a DDS domain of this session (ROS_DOMAIN_ID as set, else the lowest
# free one, reserved while the session runs), never on domain 0 (the default of every ROS 2 process on the host,
# a robot's included), with localhost discovery unless ROS_AUTOMATIC_DISCOVERY_RANGE is set: two test sessions,
# main jobs or a live system cannot cross. Main jobs the tests start take a domain of their own (run_suite
# --domain auto) unless a test gives them the session's (--domain env) to talk to them.
SESSION_DOMAIN = session_domain()
