"""One ``--set KEY=VALUE`` parser and one JSON encoder for both packages."""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib

import numpy as np

__all__ = ["parse_assignment", "jsonable", "dumps"]


def parse_assignment(text: str) -> tuple[str, object]:
    """'KEY=VALUE' -> (KEY, VALUE) with VALUE read as a TOML literal; bare words are strings.

    ``Ra=1e-3`` gives a float, ``patches=[[0.3,0.7]]`` a list, ``method=ida`` the string "ida".
    """
    if "=" not in text:
        raise ValueError(f"--set {text!r} is not allowed: it must be KEY=VALUE")
    key, value = (s.strip() for s in text.split("=", 1))
    if not key:
        raise ValueError(f"--set {text!r} is not allowed: the KEY before '=' is empty")
    try:
        return key, tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        return key, value


def jsonable(o):
    """A copy of o that json can write: numpy scalars and arrays, tuples, dataclasses and
    paths become plain numbers, lists, dicts and strings; non-finite floats become null."""
    if dataclasses.is_dataclass(o) and not isinstance(o, type):
        return jsonable(dataclasses.asdict(o))
    if isinstance(o, dict):
        return {str(k): jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return jsonable(o.tolist())
    if isinstance(o, np.generic):
        return jsonable(o.item())
    if isinstance(o, float):
        return o if math.isfinite(o) else None   # strict JSON has no NaN / Infinity
    if o is None or isinstance(o, (bool, int, str)):
        return o
    return str(o)


def dumps(obj, indent: int | None = 2) -> str:
    """json.dumps of jsonable(obj)."""
    return json.dumps(jsonable(obj), indent=indent, allow_nan=False)


def toml_value(v) -> str:
    """A Python value as the TOML literal that --set reads back to it."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"{v!r} is not a finite number")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"{v!r}: a scene value is a number, a string, a bool or a list of them")


def as_sets(sets) -> list[str]:
    """Scene overrides as the --set strings: a list of 'KEY=VALUE', one such string, or a dict {KEY: value}."""
    if sets is None:
        return []
    if isinstance(sets, str):
        return [sets]
    if isinstance(sets, dict):
        return [f"{k}={toml_value(v)}" for k, v in sets.items()]
    out = list(sets)
    if not all(isinstance(s, str) for s in out):
        raise TypeError(f"sets = {sets!r}: give 'KEY=VALUE' strings or a dict {{KEY: value}}")
    return out
