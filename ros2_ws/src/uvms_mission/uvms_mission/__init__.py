"""uvms_mission package."""
