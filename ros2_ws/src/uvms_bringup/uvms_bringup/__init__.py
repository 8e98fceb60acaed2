"""uvms_bringup: composes the suite (main job, suite table, container, launch file, closed loop)."""
