"""The generic schema machinery behind :mod:`hri_tools.config`: ranges, field metadata,
building a section dataclass from a YAML mapping and checking each value.

A field's metadata may hold ``check`` (a :class:`Range` or a predicate whose docstring
says what is allowed), ``choices``, ``len`` and ``abs_max`` (lists) and ``doc``. Every
error is a :class:`~hri_tools.config_rules.ConfigError` naming the dotted key. The
cross-key rules live in :mod:`hri_tools.config_rules`.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass, field
from typing import Any

from hri_tools.config_rules import ConfigError
from hri_tools.errors import short

#: Smallest non-zero voxel (m): a finer grid buys nothing at the Kinect's resolution and
#: multiplies the cloud the controller sees (the voxel keys themselves overflow only
#: below about 2 µm over a 4 m scene; perception refuses that).
MIN_VOXEL = 1e-3
#: Longest string value (characters).
MAX_STRING = 4096


@dataclass(frozen=True)
class Range:
    """An allowed interval ``lo .. hi`` (``None``: unbounded), ends open or closed."""

    lo: float | None = None
    hi: float | None = None
    open_lo: bool = False
    open_hi: bool = False

    def __call__(self, v: float) -> bool:
        if self.lo is not None and (v <= self.lo if self.open_lo else v < self.lo):
            return False
        return not (self.hi is not None and (v >= self.hi if self.open_hi else v > self.hi))

    def __str__(self) -> str:
        parts = []
        if self.lo is not None:
            parts.append(f"{'>' if self.open_lo else '≥'} {self.lo:g}")
        if self.hi is not None:
            parts.append(f"{'<' if self.open_hi else '≤'} {self.hi:g}")
        return "must be " + " and ".join(parts)


#: ``> 0``, unbounded above.
POSITIVE = Range(0.0, open_lo=True)


def voxel(v: float) -> bool:
    return v == 0 or MIN_VOXEL <= v <= 1.0


voxel.__doc__ = f"must be 0 (off) or {MIN_VOXEL:g} .. 1 m"


def topic(v: str) -> bool:
    """a topic name: starts with /, no whitespace"""
    return v.startswith("/") and not any(c.isspace() for c in v)


def topic_or_sibling(v: str) -> bool:
    """a topic name starting with /, or empty: the image topic's camera_info sibling"""
    return v == "" or topic(v)


def num(default: float, check: Any = None, doc: str = "") -> Any:
    """A scalar field with ``default``, an optional ``check`` and a ``doc`` (its unit)."""
    return field(default=default, metadata={"check": check, "doc": doc})


def type_name(tp: Any) -> str:
    """The name of a type hint, for an error message."""
    return getattr(tp, "__name__", str(tp))


def build(tp: Any, value: Any, path: str, base: Any) -> Any:
    """``value`` (parsed YAML) as type ``tp``, merged over ``base`` key by key.

    ``path`` is the dotted key of ``value`` (``""`` at the top); ``base`` the current
    value (``None``: the field defaults). Unknown keys, wrong types, non-finite numbers
    and failed field checks raise :class:`ConfigError` naming the key.
    """
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"{path or 'config'}: expected a mapping, got {short(value)}",
                              path)
        hints = typing.get_type_hints(tp)
        names = {f.name: f for f in dataclasses.fields(tp)}
        unknown = sorted(set(value) - set(names))
        if unknown:
            where = f"{path}." if path else ""
            raise ConfigError(f"{where}{short(unknown[0])[1:-1][:60]}: unknown key "
                              f"(known: {', '.join(names)})", f"{where}{unknown[0]}")
        kwargs = {}
        for name, f in names.items():
            key = f"{path}.{name}" if path else name
            current = getattr(base, name) if base is not None else default_of(f)
            if name in value:
                v = build(hints[name], value[name], key, current)
                check_value(f, v, key)
                kwargs[name] = v
            else:
                kwargs[name] = current
        return tp(**kwargs)
    if origin is dict:
        _, vtp = typing.get_args(tp)
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping, got {short(value)}", path)
        out = dict(base) if base else {}
        for k, v in value.items():
            out[str(k)] = build(vtp, v, f"{path}.{k}", out.get(str(k)))
        return out
    if origin is list:
        (etp,) = typing.get_args(tp)
        if not isinstance(value, list):
            raise ConfigError(f"{path}: expected a list, got {short(value)}", path)
        return [build(etp, v, f"{path}[{i}]", None) for i, v in enumerate(value)]
    if origin in (typing.Union, types.UnionType):
        raise ConfigError(f"{path}: unsupported type")  # pragma: no cover
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}: expected a number, got {short(value)}", path)
        try:
            x = float(value)
        except OverflowError:
            x = math.inf
        if not math.isfinite(x):
            raise ConfigError(f"{path}: expected a finite number, got {short(value)}", path)
        return x
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {short(value)}", path)
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {short(value)}", path)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {short(value)}", path)
        if len(value) > MAX_STRING:
            raise ConfigError(f"{path}: string longer than {MAX_STRING} characters", path)
        return value
    raise ConfigError(f"{path}: unsupported type {type_name(tp)}")  # pragma: no cover


def default_of(f: dataclasses.Field) -> Any:
    """The default of field ``f`` (``None`` for a required field: it must be given)."""
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None


def check_value(f: dataclasses.Field, v: Any, key: str) -> None:
    """Raise :class:`ConfigError` naming ``key`` when ``v`` breaks ``f``'s metadata
    (``check``, ``choices``, ``len``, ``abs_max``)."""
    meta = f.metadata
    check = meta.get("check")
    if check is not None and not check(v):
        why = (str(check) if check.hi is not None else "") if isinstance(check, Range) \
            else (check.__doc__ or "")
        raise ConfigError(f"{key}: value {short(v)} out of range" + (f" ({why})" if why else ""),
                          key)
    if "choices" in meta and v not in meta["choices"]:
        shown = ", ".join(c or '"" (unset)' for c in meta["choices"])
        raise ConfigError(f"{key}: {short(v)} is not one of {shown}", key)
    if "len" in meta and len(v) != meta["len"]:
        raise ConfigError(f"{key}: expected {meta['len']} values, got {len(v)}", key)
    bound = meta.get("abs_max")
    if bound is not None and any(abs(x) > bound for x in v):
        raise ConfigError(f"{key}: value {short(v)} out of range (|x| ≤ {bound:g})", key)
