"""Collision geometry read as Bullet reads it: a multi-object OBJ mesh in pieces."""

from __future__ import annotations

import pytest


def test_an_obj_of_several_sections_is_one_piece_each(tmp_path):
    """A multi-object OBJ (V-HACD) gives one vertex set per ``o``/``g`` section, as
    Bullet makes one convex hull of each (relative indices too); a face without its
    vertex, or a word where a number is, is one MeshError naming the file."""
    from hri_tools.robot.collision import MeshError, _obj_sections

    good = tmp_path / "pieces.obj"
    good.write_text("o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\ng b\nf -1 -2 -3\n")
    v, pieces = _obj_sections(good)
    assert v.shape == (4, 3) and [p.tolist() for p in pieces] == [[0, 1, 2], [1, 2, 3]]
    one = tmp_path / "one.obj"
    one.write_text("o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert _obj_sections(one) is None  # one section: the mesh's own hull
    for text in ("o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\no b\nf 1 2 9\n",
                 "o a\nv 0 0 0\nv 1 0 0\nv 0 1 x\nf 1 2 3\no b\nf 1 2 3\n"):
        bad = tmp_path / "bad.obj"
        bad.write_text(text)
        with pytest.raises(MeshError, match=r"bad\.obj"):
            _obj_sections(bad)
