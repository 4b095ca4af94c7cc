"""The region inspection: singular points on the faces, singular sets inside, graded faces."""

from __future__ import annotations

import numpy as np
import pytest

from extjac import polycrank as pc
from extjac.augmenters.region_check import inspect_region
from extjac.codistribution import TaskCodistribution
from extjac.errors import RegionError
from extjac.quadrature import Region


def test_region_containing_a_singularity(polycrank_task):
    lower = np.array(pc.REGION_D_LOWER)
    upper = np.array(pc.REGION_D_UPPER)
    lower[4], upper[4] = 2.0, 4.0  # contains x5 = π
    with pytest.raises(RegionError, match=r"contains a singular configuration of omega near x = .*crossed along x5"):
        inspect_region(pc.codistribution(), Region(lower, upper))
    with pytest.raises(RegionError, match="contains a singular configuration"):
        inspect_region(TaskCodistribution(polycrank_task, leaf=(3,)), Region(lower, upper))


def test_regular_region_passes_inspection():
    report = inspect_region(pc.codistribution(), pc.region_d())
    assert 1e-7 < report.min_leaf_determinant < 1e-5  # the corner of D nearest to both singularities


def test_report_names_the_graded_faces_and_the_dependent_coordinates():
    report = inspect_region(pc.codistribution(), pc.region_d())
    assert report.dependent == (0, 1, 2, 3, 4)
    assert report.graded_faces == {0: "both", 1: "both", 4: "upper"}
    doc = report.to_dict()
    assert doc["dependent"] == ["x1", "x2", "x3", "x4", "x5"]
    assert doc["graded_faces"] == {"x1": "both", "x2": "both", "x5": "upper"}
    assert doc["face_growth"]["x5 upper"] > 3.0 > doc["face_growth"]["x5 lower"]
