"""Simulation: the closed loop on the nonlinear plant, integrators, metrics, results, open-loop runs."""
