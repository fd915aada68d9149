"""The metrics schema (``metrics.schema.json``, JSON Schema draft 2020-12; docs/metrics.md):
load it, and validate a ``metrics.json`` or ``summary.json`` document against it."""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Sequence
from functools import cache
from pathlib import Path
from typing import Any, NamedTuple

from hri_tools.errors import InputError
from hri_tools.replay.metrics_common import SCHEMA_VERSION

SCHEMA_PATH = Path(__file__).with_name("metrics.schema.json")

__all__ = ["SCHEMA_PATH", "SCHEMA_VERSION", "MetricsSchemaError", "NonFinite", "load_schema",
           "non_finite", "token", "validate"]

#: Why a NaN or an infinity is refused, wherever it is.
NOT_STRICT = ("not strict JSON (a number that is not defined is null, with "
              "<key>_null_reason beside it)")


class MetricsSchemaError(InputError):
    """A metrics document does not follow the schema; ``.path`` is the file (or
    None), ``.field`` the JSON path of the first error, ``.reason`` what is wrong."""

    def __init__(self, path: str | Path | None, field: str, reason: str) -> None:
        where = f"{path}: " if path is not None else ""
        super().__init__(f"{where}{field}: {reason} (metrics schema {SCHEMA_VERSION}, "
                         f"docs/metrics.md)")
        self.path = None if path is None else str(path)
        self.field = field
        self.reason = reason


@cache
def load_schema() -> dict[str, Any]:
    """The schema, parsed (the packaged ``metrics.schema.json``)."""
    return json.loads(SCHEMA_PATH.read_text())


class NonFinite(NamedTuple):
    """A NaN or an infinity in a document: ``field`` its JSON path, ``value`` it."""

    field: str
    value: float


def _json_path(parts: Sequence[str | int]) -> str:
    """``$.runs.avoidance.series.t_s[3]``: a JSON path of keys and indices."""
    return "$" + "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in parts)


def _non_finite(x: Any, at: list[str | int]) -> Iterator[NonFinite]:
    if isinstance(x, float) and not math.isfinite(x):
        yield NonFinite(_json_path(at), x)
    elif isinstance(x, dict):
        for k, v in x.items():
            yield from _non_finite(v, [*at, str(k)])
    elif isinstance(x, list | tuple):
        for i, v in enumerate(x):
            yield from _non_finite(v, [*at, i])


def non_finite(doc: Any) -> NonFinite | None:
    """The first NaN or infinity in ``doc`` (a parsed JSON document, walked in
    its key order), None when there is none.
    ``json.loads`` accepts the tokens ``NaN`` and ``Infinity`` and JSON Schema's
    ``number`` accepts the floats they give, so the schema alone cannot refuse them."""
    return next(_non_finite(doc, []), None)


def token(x: float) -> str:
    """The JSON token that gives the non-finite float ``x``: NaN, Infinity, -Infinity."""
    return "NaN" if math.isnan(x) else "Infinity" if x > 0 else "-Infinity"


def validate(doc: Any, path: str | Path | None = None) -> None:
    """Raise :class:`MetricsSchemaError` (the first error, the deepest field) unless
    ``doc`` is a valid metrics or summary document; ``path`` names its file. A NaN
    or an infinity anywhere is an error (:func:`non_finite`), before the schema."""
    bad = non_finite(doc)
    if bad is not None:
        raise MetricsSchemaError(path, bad.field, f"{token(bad.value)} is {NOT_STRICT}")
    try:
        import jsonschema
    except ImportError:  # pragma: no cover - a dependency
        raise InputError("validating metrics needs the 'jsonschema' package "
                         "(pip install jsonschema)") from None
    validator = jsonschema.Draft202012Validator(load_schema())
    error = jsonschema.exceptions.best_match(validator.iter_errors(doc))
    if error is not None:
        raise MetricsSchemaError(path, _json_path(error.absolute_path), error.message)
