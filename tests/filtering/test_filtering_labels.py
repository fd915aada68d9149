"""Label codes: classes, counts, well-formedness."""

from __future__ import annotations

import numpy as np

from hri_tools.filtering import labels as lab


def test_classes_and_counts() -> None:
    img = np.array([[0, 1, 22, 1999], [2000, 2001, 2002, 2000]], dtype=np.uint16)
    assert lab.classify(img).tolist() == [[0, 1, 1, 1], [2, 3, 4, 2]]
    assert lab.counts(img) == {"no_reading": 1, "robot": 3, "kept": 2, "out_of_reach": 1,
                               "out_of_range": 1}
    assert lab.unlabelled(img) == 0
    assert lab.robot_mask(img).sum() == 3
    assert lab.valid_mask(img).sum() == 6
    bad = img.copy()
    bad[0, 0] = 2500
    assert lab.unlabelled(bad) == 1


def test_link_names() -> None:
    img = np.array([[1, 1, 3, 2000]], dtype=np.uint16)
    assert lab.link_names(img, ("a", "b", "c")) == {"a": 2, "c": 1}
