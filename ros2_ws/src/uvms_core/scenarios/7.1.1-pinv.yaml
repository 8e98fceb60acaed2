# Thesis §7.1.1, second variant: the vehicle is secondary too. Six secondary
# variables for three equations: Moore-Penrose pseudo-inverse (all weights 1),
# so the vehicle moves during the whole task.
extends: 7.1.1.yaml
name: "7.1.1 straight-line task, vehicle secondary (Moore-Penrose)"
systems:
  uvms1:
    states:
      stationary: {primary: []}
