"""Design screening: evaluate a family of scenes over a parameter grid, in parallel, resumably.

Contract
--------
:func:`screen` takes a base scene specification (the dict of a scene file, see
:func:`~granular_graph.topologies.from_spec`), the parameters to vary and an
objective, and returns a :class:`pandas.DataFrame` with one row per design:
its varied parameters under their own names, ``objective``, and ``key`` (a
SHA-256 of the design's resolved scene and the objective's name).

* Parameters are named as in the spec: builder keywords by their own name
  (``alpha_deg``, ``levels``, ...), the excitation as ``amplitude`` or
  ``striker_velocity``, the bead as ``bead.diameter`` / ``bead.material``.
* Objectives by name (:data:`OBJECTIVES`) on the analytic leading pass --
  ``max_exit_amplitude``, ``middle_exit_amplitude`` (the exit nearest r = 0),
  ``exit_spread`` (the slope of log F against |r|: how fast amplitudes fall off
  to the sides; larger is more directional), ``arrival_spread`` (latest minus
  earliest exit arrival, s) -- or any picklable callable taking a
  :class:`~granular_graph.propagation.Propagation` and returning a float.
* Work goes out in chunks to an executor: ``None`` (in-process), any
  :class:`concurrent.futures.Executor` (a process pool, or a Dask cluster's
  ``Client(...).get_executor()``).  Worker processes run with numba and BLAS
  limited to one thread.  Rows are gathered, deduplicated by key and written by
  the calling process only, so a worker that dies mid-chunk (its chunk is
  rerun by the executor, or by the next call) neither loses nor duplicates a row.
* With ``out`` (CSV, or Parquet when pyarrow is installed) every finished
  chunk is appended at once; calling :func:`screen` again with the same file
  skips the designs whose keys it already holds (resume).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
from concurrent.futures import Executor, as_completed
from pathlib import Path
from typing import Callable

import numpy as np

from .errors import GranularGraphError, SceneError
from .scenefile import load_sweep  # the sweep-file reader lives with the scene files; re-exported

__all__ = ["OBJECTIVES", "screen", "design_grid", "design_key", "evaluate_designs", "load_sweep", "grid_values"]


def _exit_arrays(res):
    """``(amplitude, log amplitude, time)`` as (B, X) arrays and the exits' ``r``, of one result or a batch.

    ``res`` is a :class:`~granular_graph.propagation.Propagation` (or any object with
    ``.exits`` rows: node, r, amplitude, log_amplitude, time -- a DEM result's view) or a
    :class:`~granular_graph.batch.BatchResult`.
    """
    if hasattr(res, "exits"):
        rows = res.exits
        return (np.array([[row.amplitude for row in rows]]), np.array([[row.log_amplitude for row in rows]]),
                np.array([[row.time for row in rows]]), [row.r for row in rows])
    return res.amplitude, res.log_amplitude, res.time, list(res.r)


def _max_exit(res):
    return _single(res, _exit_arrays(res)[0].max(axis=1))


def _middle_exit(res):
    amp, _, _, r = _exit_arrays(res)
    known = [q for q, x in enumerate(r) if x is not None] or list(range(len(r)))
    col = min(known, key=lambda q: abs(r[q]) if r[q] is not None else 0.0)
    return _single(res, amp[:, col])


def _exit_spread(res):
    _, lf, _, r = _exit_arrays(res)
    cols = [q for q, x in enumerate(r) if x is not None]
    x = np.array([abs(r[q]) for q in cols])
    if len(cols) < 2 or np.ptp(x) == 0:
        return _single(res, np.full(lf.shape[0], math.nan))
    # least-squares slope of log F against |r|, for every design at once (np.polyfit's fit, column-wise)
    slope = np.polyfit(x, lf[:, cols].T, 1)[0]
    return _single(res, -slope)


def _arrival_spread(res):
    t = _exit_arrays(res)[2]
    return _single(res, t.max(axis=1) - t.min(axis=1))


def _single(res, values):
    """A float for one result, the array for a batch."""
    return float(values[0]) if hasattr(res, "exits") else values


OBJECTIVES: dict[str, Callable] = {
    "max_exit_amplitude": _max_exit,
    "middle_exit_amplitude": _middle_exit,
    "exit_spread": _exit_spread,
    "arrival_spread": _arrival_spread,
}
"""Built-in objectives: ``f(result) -> float`` of a :class:`~granular_graph.propagation.Propagation`
(or a DEM result's exits), and an array over designs of a :class:`~granular_graph.batch.BatchResult`:
one formula for both, so a screened row equals the objective of its scalar pass."""


def grid_values(name: str, spec) -> list:
    """The values of one varied parameter: a list, or ``{start, stop, num}`` (inclusive).

    Examples
    --------
    >>> grid_values("alpha_deg", {"start": 30, "stop": 45, "num": 4})
    [30.0, 35.0, 40.0, 45.0]
    """
    if isinstance(spec, dict):
        unknown = set(spec) - {"start", "stop", "num"}
        if unknown or not {"start", "stop", "num"} <= set(spec):
            raise SceneError(f"vary.{name}: give a list or a table {{start, stop, num}}, got {spec!r}")
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise SceneError(f"vary.{name}.num must be an integer >= 1, got {num!r}")
        return [float(v) for v in np.linspace(spec["start"], spec["stop"], num)]
    if isinstance(spec, (list, tuple)) and spec:
        return list(spec)
    raise SceneError(f"vary.{name}: give a non-empty list or a table {{start, stop, num}}, got {spec!r}")


def design_grid(vary: dict) -> list[dict]:
    """Every combination of the varied parameters, as dicts (the last name varies fastest)."""
    names = list(vary)
    values = [grid_values(n, vary[n]) for n in names]
    return [dict(zip(names, combo)) for combo in itertools.product(*values)]


def _resolve(base: dict, params: dict) -> dict:
    """The scene spec of one design: the base with its parameters put in place."""
    spec = copy.deepcopy(base)
    for name, value in params.items():
        if name in ("amplitude", "striker_velocity"):
            spec.setdefault("source", {})
            spec["source"].pop("amplitude", None)
            spec["source"].pop("striker_velocity", None)
            spec["source"][name] = value
        elif name.startswith("bead."):
            spec.setdefault("bead", {})[name[5:]] = value
        elif "network" in spec:
            spec["network"][name] = value
        else:
            raise SceneError(f"vary.{name}: only builder scenes ([network]) take builder parameters")
    return spec


def _objective_name(objective) -> str:
    """A name that is the same in every process and run (no memory addresses)."""
    import functools

    if isinstance(objective, str):
        return objective
    if isinstance(objective, functools.partial):
        args = ", ".join([repr(a) for a in objective.args] + [f"{k}={v!r}" for k, v in sorted(objective.keywords.items())])
        return f"partial({_objective_name(objective.func)}, {args})"
    return f"{getattr(objective, '__module__', '?')}.{getattr(objective, '__qualname__', type(objective).__name__)}"


def design_key(spec: dict, objective="max_exit_amplitude") -> str:
    """SHA-256 of a resolved design and its objective (canonical JSON: sorted keys)."""
    doc = {"scene": spec, "objective": _objective_name(objective)}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=repr).encode()).hexdigest()


def _limit_threads() -> None:
    """One thread per worker: for libraries imported from now on (environment) and for
    numba if it is loaded already (its kernels here are serial, but a user's need not be)."""
    import sys

    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    if "numba" in sys.modules:
        sys.modules["numba"].set_num_threads(1)


class _DemExits:
    """A DEM result seen through the exits interface the objectives read (``.exits`` rows
    with node, r, amplitude, log_amplitude, time: the seed's measure and the peak time)."""

    def __init__(self, result):
        from types import SimpleNamespace

        self.result = result
        t0 = result.source_time()
        self.exits = tuple(SimpleNamespace(node=row["node"], r=row["r"], amplitude=row["amplitude"],
                                           log_amplitude=math.log(row["amplitude"]), time=row["time"] - t0)
                           for row in result.exits_table())


def evaluate_designs(base: dict, designs: list[dict], objective, keys=None, model: str = "analytic",
                     dem_options: dict | None = None) -> list[dict]:
    """Rows (parameters, objective, key) of ``designs``; runs in a worker process.

    Every design is built, validated and compiled on its own (about 2 ms for an
    N = 6 paper network).  A built-in objective then runs on the batched engine,
    the designs grouped by topology; a callable objective sees each design's full
    :class:`~granular_graph.propagation.Propagation`.
    ``keys`` are the designs' keys as the caller computed them (a callable
    objective's name may read differently in another process).
    """
    _limit_threads()
    from .propagation import propagate
    from .topologies import from_spec

    fn = OBJECTIVES[objective] if isinstance(objective, str) else objective
    specs = [_resolve(base, params) for params in designs]
    if model == "analytic" and isinstance(objective, str):
        values = _batched_objective(specs, fn)
    else:
        values = []
        for spec in specs:
            G = from_spec(spec)
            if model == "dem":
                from .dem import simulate

                values.append(float(fn(_DemExits(simulate(G, **(dem_options or {}))))))
            else:
                values.append(float(fn(propagate(G))))
    return [{**params, "objective": float(value), "key": keys[k] if keys is not None else design_key(spec, objective)}
            for k, (params, spec, value) in enumerate(zip(designs, specs, values))]


def _batched_objective(specs: list[dict], fn) -> list[float]:
    """A built-in objective of every design, the designs grouped by topology and each group run
    on the leading-pass engine at once (:mod:`granular_graph.batch`)."""
    from .batch import propagate_batch, stack
    from .compile import compile_scene
    from .topologies import from_spec

    scenes = [compile_scene(from_spec(spec)) for spec in specs]
    groups: dict = {}
    for k, sc in enumerate(scenes):
        groups.setdefault((sc.topology(), tuple(r.r for r in sc.exits)), []).append(k)
    values = [math.nan] * len(scenes)
    for members in groups.values():
        out = fn(propagate_batch(stack([scenes[k] for k in members])))
        for k, v in zip(members, out):
            values[k] = float(v)
    return values


def _read_done(out: Path):
    import pandas as pd

    if not out.exists():
        return None
    return pd.read_parquet(out) if out.suffix == ".parquet" else pd.read_csv(out)


def _append(out: Path, rows: list[dict]) -> None:
    import pandas as pd

    frame = pd.DataFrame(rows)
    if out.suffix == ".parquet":
        old = pd.read_parquet(out) if out.exists() else None
        (frame if old is None else pd.concat([old, frame], ignore_index=True)).to_parquet(out, index=False)
    else:
        frame.to_csv(out, mode="a", header=not out.exists(), index=False)


def screen(
    base: dict,
    vary: dict | list,
    *,
    objective: str | Callable = "max_exit_amplitude",
    executor: Executor | None = None,
    out: str | Path | None = None,
    chunk: int = 64,
    progress: Callable[[int, int], None] | None = None,
    model: str = "analytic",
    dem_options: dict | None = None,
):
    """Evaluate every design of a sweep; see the module docstring.

    Parameters
    ----------
    base : dict
        The scene spec every design starts from (a scene file's contents).
    vary : dict or list of dict
        ``name -> values`` (a grid: every combination) or a list of designs.
    objective : str or callable
        A name of :data:`OBJECTIVES`, or ``f(Propagation) -> float``.
    executor : concurrent.futures.Executor, optional
        Where chunks run (default: in this process).
    out : path, optional
        CSV or Parquet file that receives rows as chunks finish; existing rows are kept
        and their designs skipped.
    chunk : int
        Designs per task.
    progress : callable, optional
        Called as ``progress(done, total)`` after every chunk.
    model : {"analytic", "dem"}
        The leading pass (default), or a DEM run per design (a campaign of a handful of
        designs, seconds to minutes each, through the same executor); the objectives then
        read the DEM's exits (the seed's measure, times from the source's peak).
    dem_options : dict, optional
        Keyword arguments of :func:`~granular_graph.dem.simulate.simulate` (mode, integrator, ...).

    Returns
    -------
    pandas.DataFrame
        One row per design, in grid order.

    Examples
    --------
    >>> base = {"network": {"builder": "paper_network", "levels": 2}}
    >>> df = screen(base, {"alpha_deg": [30.0, 45.0]}, objective="middle_exit_amplitude")
    >>> [round(v, 3) for v in df["objective"]]
    [25.441, 21.468]
    """
    import pandas as pd

    if model not in ("analytic", "dem"):
        raise GranularGraphError(f"model must be 'analytic' or 'dem', got {model!r}")
    if isinstance(objective, str) and objective not in OBJECTIVES:
        raise GranularGraphError(f"objective {objective!r} is unknown; valid: {', '.join(OBJECTIVES)}")
    if not (isinstance(chunk, int) and chunk >= 1):
        raise GranularGraphError(f"chunk must be an integer >= 1, got {chunk!r}")
    designs = design_grid(vary) if isinstance(vary, dict) else [dict(d) for d in vary]
    if not designs:
        raise GranularGraphError("the sweep has no designs")
    tag = objective if model == "analytic" else ("dem", objective, sorted((dem_options or {}).items()))
    keys = [design_key(_resolve(base, d), _objective_name(objective) if model == "analytic" else repr(tag))
            for d in designs]
    from .topologies import from_spec

    from_spec(_resolve(base, designs[0]))  # a bad base or parameter fails here, once, with its key named
    out_path = Path(out) if out is not None else None
    if out_path is not None and out_path.suffix not in (".csv", ".parquet"):
        raise GranularGraphError(f"out = {str(out_path)!r}: give a .csv or .parquet file")
    if out_path is not None and out_path.suffix == ".parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise GranularGraphError(f"out = {str(out_path)!r}: Parquet needs pyarrow (pip install pyarrow); "
                                     "or write a .csv") from None
    done = _read_done(out_path) if out_path is not None else None
    have = set(done["key"]) if done is not None and len(done) else set()
    todo = [(d, k) for d, k in zip(designs, keys) if k not in have]
    tasks = [todo[i:i + chunk] for i in range(0, len(todo), chunk)]
    rows: dict = {}
    if done is not None:
        for rec in done.to_dict("records"):
            rows[rec["key"]] = rec

    def collect(result):
        fresh = [r for r in result if r["key"] not in rows]
        for r in fresh:
            rows[r["key"]] = r
        if out_path is not None and fresh:
            _append(out_path, fresh)
        if progress is not None:
            progress(sum(k in rows for k in keys), len(keys))

    if executor is None:
        for task in tasks:
            collect(evaluate_designs(base, [d for d, _ in task], objective, [k for _, k in task], model,
                                     dem_options))
    else:
        futures = [executor.submit(evaluate_designs, base, [d for d, _ in task], objective, [k for _, k in task],
                                   model, dem_options) for task in tasks]
        for fut in as_completed(futures):
            collect(fut.result())
    missing = [k for k in keys if k not in rows]
    if missing:  # pragma: no cover - an executor that dropped tasks without an error
        raise GranularGraphError(f"{len(missing)} designs were not evaluated; run screen() again to resume")
    frame = pd.DataFrame([rows[k] for k in keys])
    names = list(designs[0])
    return frame[names + ["objective", "key"]]
