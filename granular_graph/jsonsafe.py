"""Strict JSON: the one place that turns results into JSON values.

Contract
--------
:func:`json_ready` makes any result document (dicts, lists, tuples, numpy
scalars and arrays, floats) a tree of plain JSON values in which no NaN or
infinity is left: a non-finite float becomes ``null`` and the dict that held it
gains a ``reason`` field naming the key and the value it replaced, unless the
producer already put a more specific ``reason`` there.  :func:`dump` writes such
a tree with ``allow_nan=False``, so a bare ``NaN`` token can never reach a
reader.  Every ``--json`` output of the CLI goes through :func:`dump`; the
result classes (:meth:`~granular_graph.dem.result.DemResult.to_dict`,
:meth:`~granular_graph.compare.CrossValidation.to_dict`) use
:func:`finite_or_none` for their own fields.

Examples
--------
>>> json_ready({"node": "exit", "r": float("nan"), "time": 1.5})
{'node': 'exit', 'r': None, 'time': 1.5, 'reason': 'r: not a finite number (nan)'}
>>> json_ready({"amplitude": None, "reason": "no pulse detected"})
{'amplitude': None, 'reason': 'no pulse detected'}
"""

from __future__ import annotations

import json
import math
import numbers

import numpy as np

__all__ = ["finite_or_none", "json_ready", "dump", "dumps"]


def finite_or_none(x):
    """``float(x)``, or None when it is NaN or infinite (or None).

    >>> finite_or_none(2), finite_or_none(float("inf")), finite_or_none(None)
    (2.0, None, None)
    """
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _scalar(value):
    """A plain Python value for a number, or ``value`` unchanged."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    return value


def json_ready(obj):
    """``obj`` as plain JSON values with every non-finite float replaced by None (module docstring)."""
    obj = _scalar(obj)
    if obj is None or isinstance(obj, (bool, int, str)):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        out, missing = {}, []
        for k, v in obj.items():
            v = _scalar(v)
            if isinstance(v, float) and not math.isfinite(v):
                missing.append(f"{k}: not a finite number ({v})")
            out[k if isinstance(k, str) else str(k)] = json_ready(v)
        if missing and out.get("reason") is None:
            out["reason"] = "; ".join(missing)
        return out
    if isinstance(obj, np.ndarray):
        return [json_ready(v) for v in obj.tolist()]
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [json_ready(v) for v in obj]
    return str(obj)  # sympy expressions, paths, ...: their text


def dumps(obj, **kwargs) -> str:
    """``json.dumps`` of :func:`json_ready` (``obj``), strict (``allow_nan=False``)."""
    return json.dumps(json_ready(obj), allow_nan=False, **kwargs)


def dump(obj, fp, *, indent: int | None = 2) -> None:
    """Write ``obj`` to ``fp`` as strict JSON (``allow_nan=False``) and a newline."""
    json.dump(json_ready(obj), fp, indent=indent, allow_nan=False)
    fp.write("\n")
