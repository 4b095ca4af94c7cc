"""The paper (Karpińska, Tchoń, Janiak 2012) on POLYCRANK: its data and closed forms (:mod:`.polycrank`),
the experiments of ``extjac reproduce`` and their report; importing it registers POLYCRANK's task."""

from ..known_tasks import KnownTask, register_task

__all__: list[str] = []


def _polycrank_task() -> KnownTask:
    """POLYCRANK's task, built on first use (``import extjac`` stays light)."""
    from .polycrank.task import POLYCRANK_TASK

    return POLYCRANK_TASK


register_task("polycrank", "tool", _polycrank_task)
