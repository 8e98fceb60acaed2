"""uvms_guidance package."""
