"""Visualisation: matplotlib figures and meshcat animations (optional heavy imports inside)."""
