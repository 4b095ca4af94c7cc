"""Hosts for extjac's designs in other IK libraries; each module imports its host itself, so
this package imports nothing (``extjac.integrations.pink_task``: a pink task)."""
