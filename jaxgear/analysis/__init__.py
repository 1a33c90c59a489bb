"""Analyses on any drivetrain: modes, linear response, simulation, sweeps, transients, sensitivities."""
