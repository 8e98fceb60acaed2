"""uvms_core: the suite's pure-Python core (no rclpy)."""
