"""The bad-input corpus's shared parts: the :class:`Case` record and the inputs the cases use.

The cases live in ``corpus_*.py`` by area; ``tests/test_bad_inputs.py`` runs them all
through the Python API and the command line.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import extjac
from extjac import polycrank as pc
from extjac.augmenters import DesignInfo, random_polynomial_augmenter

P1 = pc.PROBLEM_1
X0 = [str(v) for v in P1.x0]
TARGET = [str(v) for v in P1.target]
SINGULAR_X0 = ["0.8", "2.356", "1.571", "0", "0", "0.5", "0.2"]  # x4 = x5 = 0: rank 5


def polycrank():
    return extjac.load_robot("polycrank")


def task(chart="zxz", frame="tool"):
    return extjac.FrameTaskMap(polycrank(), frame, chart)


def region_args(lower, upper):
    return ["--region"] + [f"{float(a)!r},{float(b)!r}" for a, b in zip(lower, upper, strict=True)]


def d_with(j, lo=None, hi=None):
    lower, upper = np.array(pc.REGION_D_LOWER), np.array(pc.REGION_D_UPPER)
    if lo is not None:
        lower[j] = lo
    if hi is not None:
        upper[j] = hi
    return lower, upper


# ------------------------------------------------------------------------ input files
def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


URDFS = {
    "malformed.urdf": '<robot name="r"><link name="a"></robot>',
    "dangling.urdf": ('<robot name="r"><link name="a"/><joint name="j" type="revolute"><parent link="a"/>'
                      '<child link="b"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'),
    "meshless.urdf": ('<robot name="r"><link name="a"><visual><geometry><mesh filename="package://gone/m.stl"/>'
                      "</geometry></visual></link></robot>"),
}


def augmenter_file(tmp: Path, kind: str) -> Path:
    path = tmp / f"{kind}.json"
    if kind == "truncated":
        text = json.dumps(pc.eq28_augmenter().to_dict())
        return write(path, text[: len(text) // 2])
    doc = pc.eq28_augmenter().to_dict()
    if kind == "version":
        doc["version"] = 99
    elif kind == "robot":
        doc = random_polynomial_augmenter(7, info=DesignInfo("panda", "panda_hand")).to_dict()
    elif kind == "frame":
        doc["frame"] = "link7"
    return write(path, json.dumps(doc))


@dataclass
class Case:
    """One bad input: what the API raises and what the CLI says."""

    name: str
    error: type
    fragment: str
    api: Callable[[Path], Any]
    cli: Callable[[Path], list[str]]
    cli_fragment: str | None = None
    inputs: Callable[[Path], None] = field(default=lambda tmp: None)


def make_urdfs(tmp):
    for name, text in URDFS.items():
        write(tmp / name, text)


