"""``hri_tools.geometry`` re-exports the lens functions that other packages and the
commands use (``hri filter``, ``hri replay`` and ``hri calibrate`` print ``lens_note``)
beside the camera classes, listed in ``__all__`` (docs/api.md)."""

from __future__ import annotations

import hri_tools.geometry as geometry
from hri_tools.geometry import distortion


def test_the_lens_functions_are_exported_with_the_cameras():
    names = ("DistortedCamera", "DistortionError", "camera_with_distortion", "fold_radius",
             "lens_note", "lens_summary")
    assert set(names) <= set(geometry.__all__)
    for n in names:
        assert getattr(geometry, n) is getattr(distortion, n), n
