"""The paper (Karpińska, Tchoń, Janiak 2012) on POLYCRANK: its data and closed forms
(:mod:`.polycrank`), the experiments of ``extjac reproduce`` and their report."""

from . import polycrank

__all__ = ["polycrank"]
