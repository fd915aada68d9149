"""What one control cycle did: :class:`CycleRecord`, and stacking a run's records.

A record is one flat float64 row (:class:`RecordLayout` says where each field
lies), filled by the compiled cycle (:mod:`hri_tools.control.fused`) in place:
no per-field arrays are built while the loop runs. The fields are read as
attributes (read-only views of the row); :func:`stack` turns a run's rows into
one array per field.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: Every field, in row order (``message`` is a string kept beside the row).
FIELDS: tuple[str, ...] = (
    "t", "dt", "tau", "status", "regulating", "waypoint", "theta", "p", "quat", "p_d",
    "pd_dot", "q_d", "e_p", "e_o", "v_p", "v_o", "f_r", "fdot_r", "f_r_mod", "beta", "gamma",
    "d_ee", "eta", "sigma", "w_diag", "u_task", "u_null", "u", "manipulability", "scale",
    "message")

# Row index of each field (F_*), in FIELDS order without "message"; the compiled
# cycle uses these constants, :class:`RecordLayout` the same numbers.
(F_T, F_DT, F_TAU, F_STATUS, F_REGULATING, F_WAYPOINT, F_THETA, F_P, F_QUAT, F_P_D, F_PD_DOT,
 F_Q_D, F_E_P, F_E_O, F_V_P, F_V_O, F_F_R, F_FDOT_R, F_F_R_MOD, F_BETA, F_GAMMA, F_D_EE, F_ETA,
 F_SIGMA, F_W_DIAG, F_U_TASK, F_U_NULL, F_U, F_MANIPULABILITY, F_SCALE) = range(30)

_SIZES: dict[str, int | str] = {
    "theta": "n", "p": 3, "quat": 4, "p_d": 3, "pd_dot": 3, "q_d": 4, "e_p": 3, "e_o": 3,
    "v_p": 3, "v_o": 3, "f_r": 3, "fdot_r": 3, "f_r_mod": 3, "eta": "k", "sigma": "n",
    "w_diag": "n", "u_task": "n", "u_null": "n", "u": "n"}
_INTS = ("status", "waypoint")
_BOOLS = ("regulating",)


class RecordLayout:
    """Where each field of a record lies in its row, for ``n`` joints and ``k``
    link segments: ``offsets[i]`` is the start of field ``FIELDS[i]``."""

    def __init__(self, n: int, k: int) -> None:
        self.n = int(n)
        self.k = int(k)
        offsets, pos = [], 0
        self.slices: dict[str, slice | int] = {}
        for name in FIELDS[:-1]:
            size = _SIZES.get(name, 1)
            size = self.n if size == "n" else self.k if size == "k" else int(size)
            offsets.append(pos)
            self.slices[name] = slice(pos, pos + size) if name in _SIZES else pos
            pos += size
        self.offsets = np.array(offsets, dtype=np.int64)
        self.size = pos

    def __eq__(self, other: object) -> bool:
        return isinstance(other, RecordLayout) and (self.n, self.k) == (other.n, other.k)

    def __hash__(self) -> int:
        return hash((self.n, self.k))

    def empty(self) -> Array:
        """A row of NaNs."""
        return np.full(self.size, np.nan)


class CycleRecord:
    """One cycle: inputs, errors, every term of the law, distances and the status.

    Fields (attributes, read-only): ``t``, ``dt``, ``tau`` (s), ``status`` (int,
    :class:`~hri_tools.control.status.Status` flags), ``regulating`` (bool),
    ``waypoint`` (int, −1 without waypoints), ``theta`` (n), ``p``, ``quat``, ``p_d``,
    ``pd_dot``, ``q_d``, ``e_p``, ``e_o``, ``v_p``, ``v_o``, ``f_r``, ``fdot_r``,
    ``f_r_mod`` (3 or 4), ``beta``, ``gamma``, ``d_ee``, ``eta`` (per link segment),
    ``sigma``, ``w_diag``, ``u_task``, ``u_null``, ``u`` (n), ``manipulability``,
    ``scale`` and ``message`` (str).

    Vectors are in the base frame. ``e_o``/``v_o`` are zero for a position
    task; distances are inf without obstacle points; ``beta``/``gamma`` are NaN
    when Algorithm I did not run. ``eta`` is per link segment, measured to the
    segment axis (subtract the link radius for the surface clearance).
    """

    __slots__ = ("layout", "message", "row")

    def __init__(self, row: Array, layout: RecordLayout, message: str = "") -> None:
        row.flags.writeable = False
        self.row = row
        self.layout = layout
        self.message = message

    @property
    def eta_min(self) -> float:
        """The smallest link-obstacle distance of the cycle (inf without points)."""
        eta = self.eta
        return float(np.min(eta)) if eta.size else float("inf")

    def as_dict(self) -> dict[str, object]:
        """Every field by name."""
        return {name: getattr(self, name) for name in FIELDS}

    def __repr__(self) -> str:
        return f"CycleRecord(t={self.t!r}, status={self.status!r}, message={self.message!r})"

    def __getstate__(self) -> tuple[Array, RecordLayout, str]:
        return self.row, self.layout, self.message

    def __setstate__(self, state: tuple[Array, RecordLayout, str]) -> None:
        self.__init__(*state)  # type: ignore[misc]


def _field(name: str) -> property:
    def get_float(self: CycleRecord) -> float:
        return float(self.row[self.layout.slices[name]])

    def get_int(self: CycleRecord) -> int:
        return int(self.row[self.layout.slices[name]])

    def get_bool(self: CycleRecord) -> bool:
        return bool(self.row[self.layout.slices[name]])

    def get_array(self: CycleRecord) -> Array:
        return self.row[self.layout.slices[name]]

    getter = (get_array if name in _SIZES else get_int if name in _INTS
              else get_bool if name in _BOOLS else get_float)
    return property(getter, doc=f"The record's ``{name}``.")


for _name in FIELDS[:-1]:
    setattr(CycleRecord, _name, _field(_name))


def stack(records: Sequence[CycleRecord]) -> dict[str, np.ndarray]:
    """A run's records as arrays, one per field, first axis = cycle (``status``
    and ``waypoint`` int64, ``regulating`` bool, ``message`` object)."""
    if not records:
        return {name: np.array([], dtype=object if name == "message" else None)
                for name in FIELDS}
    layout = records[0].layout
    if any(r.layout != layout for r in records):
        raise ValueError("stack: records of different layouts (joints, segments)")
    return _columns(np.stack([r.row for r in records]), layout,
                    np.array([r.message for r in records], dtype=object))


def _columns(rows: Array, layout: RecordLayout, messages: np.ndarray) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for name in FIELDS[:-1]:
        col = rows[:, layout.slices[name]]
        if name in _INTS:
            col = col.astype(np.int64)
        elif name in _BOOLS:
            col = col.astype(bool)
        out[name] = np.ascontiguousarray(col)
    out["message"] = messages
    return out


class RecordLog:
    """A run's records in cycle order: single records (:meth:`append`) and blocks
    of rows from compiled cycles (:meth:`extend`, no message)."""

    def __init__(self, layout: RecordLayout) -> None:
        self.layout = layout
        self._blocks: list[Array] = []
        self._messages: dict[int, str] = {}
        self._n = 0

    def __len__(self) -> int:
        return self._n

    def append(self, record: CycleRecord) -> None:
        """One cycle's record."""
        if record.layout != self.layout:
            raise ValueError("RecordLog: a record of another layout (joints, segments)")
        if record.message:
            self._messages[self._n] = record.message
        self._blocks.append(record.row.reshape(1, -1))
        self._n += 1

    def extend(self, rows: Array) -> None:
        """Rows (K, layout.size) of K cycles, in order."""
        if rows.ndim != 2 or rows.shape[1] != self.layout.size:
            raise ValueError(f"RecordLog: rows of shape {rows.shape}, expected "
                             f"(K, {self.layout.size})")
        rows.flags.writeable = False
        self._blocks.append(rows)
        self._n += rows.shape[0]

    def last(self) -> CycleRecord | None:
        """The latest cycle's record (a copy of its row, with its message); None when
        empty. Empty blocks (a compiled run of zero cycles) are skipped."""
        for block in reversed(self._blocks):
            if len(block):
                return CycleRecord(block[-1].copy(), self.layout,
                                   self._messages.get(self._n - 1, ""))
        return None

    def stacked(self) -> dict[str, np.ndarray]:
        """The records as :func:`stack` gives them."""
        if not self._n:
            return stack([])
        messages = np.full(self._n, "", dtype=object)
        for i, m in self._messages.items():
            messages[i] = m
        return _columns(np.concatenate(self._blocks), self.layout, messages)
