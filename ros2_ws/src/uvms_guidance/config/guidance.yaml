# Parameters of the guidance node.
uvms_guidance:
  ros__parameters:
    period: 0.01        # guidance tick (s)
