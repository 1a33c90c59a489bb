"""The model layer: parameters, the drivetrain graph, excitations, force laws, the vector field, presets."""
