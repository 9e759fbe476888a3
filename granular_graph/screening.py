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
* Result files cannot be corrupted: ``out`` is checked before any design is
  computed (a writable folder, ``.csv`` / ``.parquet``, not a folder, and an
  existing file's columns against this sweep's -- another sweep's file is
  refused, naming both schemas); a CSV chunk is one write, flushed and fsynced,
  a Parquet file is rewritten to a temporary file and renamed over the old one.
  A last line cut by an interrupted write (or a header cut short) is dropped
  and its designs computed again, with a warning; so are malformed rows.
* Sizes are checked before anything is allocated: a sweep holds at most
  :data:`MAX_DESIGNS` designs (``max_designs=``).
* Interrupted (Ctrl-C), :func:`screen` raises :class:`ScreenInterrupted`, a
  :class:`KeyboardInterrupt` that says how many rows of the sweep ``out`` holds.
"""

from __future__ import annotations

import contextlib
import copy
import csv
import hashlib
import io
import itertools
import json
import math
import numbers
import os
import re
import signal
import tempfile
import threading
import warnings
from concurrent.futures import Executor, as_completed
from pathlib import Path
from typing import Callable

import numpy as np

from . import checks
from .errors import GranularGraphError, SceneError
from .scenefile import load_sweep  # the sweep-file reader lives with the scene files; re-exported

__all__ = ["OBJECTIVES", "MAX_DESIGNS", "ScreenInterrupted", "screen", "design_grid", "design_key",
           "evaluate_designs", "load_sweep", "grid_values", "grid_size", "saved_rows"]

MAX_DESIGNS = 1_000_000
"""Most designs one :func:`screen` call takes (a sweep's keys and rows live in memory: about
1 kB a design).  Split a larger sweep into sub-ranges, or pass ``max_designs=``."""


class ScreenInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`screen`: ``saved`` rows of the sweep's ``total`` are in ``out``
    (None without a file); calling :func:`screen` again with the same arguments resumes."""

    def __init__(self, saved: int, total: int, out: Path | None):
        super().__init__(f"{saved} rows saved to {out}" if out is not None else "no out file: nothing saved")
        self.saved, self.total, self.out = saved, total, out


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


def _grid_len(name: str, spec) -> int:
    """The number of values of one varied parameter, checked, without making them."""
    if isinstance(spec, dict):
        unknown = set(spec) - {"start", "stop", "num"}
        if unknown or not {"start", "stop", "num"} <= set(spec):
            raise SceneError(f"vary.{name}: give a list or a table {{start, stop, num}}, got {spec!r}")
        for key in ("start", "stop"):
            checks.finite_number("", f"vary.{name}.{key}", spec[key], error=SceneError)
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, numbers.Integral) or num < 1:
            raise SceneError(f"vary.{name}.num must be an integer >= 1, got {num!r}")
        return int(num)
    if isinstance(spec, (list, tuple)) and spec:
        return len(spec)
    raise SceneError(f"vary.{name}: give a non-empty list or a table {{start, stop, num}}, got {spec!r}")


def grid_size(vary: dict) -> int:
    """How many designs a grid holds (the product of its parameters' sizes), without making them.

    Examples
    --------
    >>> grid_size({"alpha_deg": {"start": 30, "stop": 45, "num": 16}, "levels": [2, 4, 6]})
    48
    """
    if not isinstance(vary, dict) or not vary:
        raise SceneError(f"vary must name at least one parameter, got {vary!r}")
    return math.prod(_grid_len(str(n), v) for n, v in vary.items())


def _check_size(vary: dict, max_designs: int) -> None:
    sizes = [_grid_len(str(n), v) for n, v in vary.items()]
    total = math.prod(sizes)
    if total > max_designs:
        shape = " x ".join(f"{s:,}" for s in sizes)
        raise SceneError(f"the sweep has {total:,} designs ({shape} over {', '.join(map(str, vary))}); the limit "
                         f"is {max_designs:,} per run: split it into sweeps over sub-ranges (or pass max_designs=)")


def grid_values(name: str, spec, *, max_designs: int = MAX_DESIGNS) -> list:
    """The values of one varied parameter: a list, or ``{start, stop, num}`` (inclusive).

    Examples
    --------
    >>> grid_values("alpha_deg", {"start": 30, "stop": 45, "num": 4})
    [30.0, 35.0, 40.0, 45.0]
    """
    n = _grid_len(name, spec)
    if n > max_designs:
        raise SceneError(f"vary.{name} has {n:,} values; the limit is {max_designs:,} designs per run: split it "
                         "into sweeps over sub-ranges (or pass max_designs=)")
    if isinstance(spec, dict):
        return [float(v) for v in np.linspace(float(spec["start"]), float(spec["stop"]), n)]
    return list(spec)


def design_grid(vary: dict, *, max_designs: int = MAX_DESIGNS) -> list[dict]:
    """Every combination of the varied parameters, as dicts (the last name varies fastest).

    The grid is sized before it is made: more than ``max_designs`` designs raise
    :class:`~granular_graph.errors.SceneError` naming the size and the limit.
    """
    _check_size(vary, max_designs)
    names = list(vary)
    values = [grid_values(n, vary[n], max_designs=max_designs) for n in names]
    return [dict(zip(names, combo)) for combo in itertools.product(*values)]


def _resolve(base: dict, params: dict) -> dict:
    """The scene spec of one design: the base with its parameters put in place."""
    if not isinstance(base, dict):
        raise SceneError(f"the base scene must be a table (a scene file's contents), got {base!r}")
    for key in ("network", "source", "bead"):
        if key in base and not isinstance(base[key], dict):
            raise SceneError(f"{key} must be a table, got {base[key]!r}")
    spec = copy.deepcopy(base)
    for name, value in params.items():
        if name in ("amplitude", "striker_velocity"):
            # The swept value wins, as a call override does in resolve_excitation: it replaces
            # [source]'s excitation and that of every listed source node.
            spec.setdefault("source", {})
            for table in [spec["source"]] + [n for n in spec.get("nodes", []) if isinstance(n, dict)
                                             and n.get("kind") == "source"] if isinstance(spec.get("nodes", []), list) else [spec["source"]]:
                table.pop("amplitude", None)
                table.pop("striker_velocity", None)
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
        nan = lambda x: math.nan if x is None else x  # noqa: E731  (no pulse detected: NaN, not a TypeError)
        self.exits = tuple(SimpleNamespace(node=row["node"], r=row["r"], amplitude=nan(row["amplitude"]),
                                           log_amplitude=math.log(nan(row["amplitude"])), time=nan(row["time"]) - t0)
                           for row in result.exits_table())


def evaluate_designs(base: dict, designs: list[dict], objective, keys=None, model: str = "analytic",
                     dem_options: dict | None = None, library=None, limit_threads: bool = True) -> list[dict]:
    """Rows (parameters, objective, key) of ``designs``; runs in a worker process.

    Every design is built, validated and compiled on its own (about 2 ms for an
    N = 6 paper network).  A built-in objective then runs on the batched engine,
    the designs grouped by topology; a callable objective sees each design's full
    :class:`~granular_graph.propagation.Propagation`.
    ``keys`` are the designs' keys as the caller computed them (a callable
    objective's name may read differently in another process).  ``model="calibrated"``
    runs the pass at the calibrated junction level with ``library``
    (:class:`~granular_graph.calibration.JunctionLibrary`).  ``limit_threads``: pin this
    process to one thread (a worker's share of the cores; not the caller's own process).
    """
    if limit_threads:
        _limit_threads()
    from .propagation import propagate
    from .topologies import from_spec

    fn = OBJECTIVES[objective] if isinstance(objective, str) else objective
    specs = [_resolve(base, params) for params in designs]
    level = {"coefficients": "calibrated", "library": library} if model == "calibrated" else {}
    if model in ("analytic", "calibrated") and isinstance(objective, str):
        values = _batched_objective(specs, fn, **level)
    else:
        values = []
        for params, spec in zip(designs, specs):
            G = from_spec(spec)
            if model == "dem":
                from .dem import simulate

                value = fn(_DemExits(simulate(G, **(dem_options or {}))))
            else:
                value = fn(propagate(G, **level))
            values.append(_objective_value(objective, params, value))
    return [{**params, "objective": float(value), "key": keys[k] if keys is not None else design_key(spec, objective)}
            for k, (params, spec, value) in enumerate(zip(designs, specs, values))]


def _objective_value(objective, params: dict, value) -> float:
    """A callable objective's result as a float, or one line naming the design."""
    import numbers

    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise GranularGraphError(f"objective {_objective_name(objective)} returned {value!r} "
                                 f"({type(value).__name__}) for the design {params!r}; it must return a number")
    return float(value)


def _batched_objective(specs: list[dict], fn, coefficients: str = "theory", library=None) -> list[float]:
    """A built-in objective of every design, the designs grouped by topology and each group run
    on the leading-pass engine at once (:mod:`granular_graph.batch`)."""
    from .batch import propagate_batch, stack
    from .compile import compile_scene
    from .topologies import from_spec

    scenes = [compile_scene(from_spec(spec), coefficients, library) for spec in specs]
    groups: dict = {}
    for k, sc in enumerate(scenes):
        groups.setdefault((sc.topology(), tuple(r.r for r in sc.exits)), []).append(k)
    values = [math.nan] * len(scenes)
    for members in groups.values():
        out = fn(propagate_batch(stack([scenes[k] for k in members])))
        for k, v in zip(members, out):
            values[k] = float(v)
    return values


_KEY = re.compile(r"[0-9a-f]{64}")


@contextlib.contextmanager
def _no_interrupt():
    """Hold back Ctrl-C (SIGINT) while a chunk is written, so a write is never torn by it: the
    interrupt is delivered when the block ends.  (Only the main thread can receive it.)"""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - a platform without directory handles
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


class _ResultFile:
    """The ``out`` file of a sweep: checked up front, read for resume, appended to atomically.

    ``columns`` is this sweep's schema (its varied parameters, ``objective``, ``key``).  An
    existing file keeps its own column order; its set of columns must be this sweep's.
    """

    def __init__(self, out, columns: list[str]):
        self.path = Path(out)
        self.columns = list(columns)
        self.kind = self.path.suffix.lower()
        self.name = f"out = {str(self.path)!r}"
        self.file_columns = list(columns)
        self.frame = None  # the rows the file holds (a DataFrame), once read
        self._check()

    def _fail(self, why: str):
        raise GranularGraphError(f"{self.name}: {why}")

    def _check(self) -> None:
        if self.kind not in (".csv", ".parquet"):
            self._fail("give a .csv or .parquet file")
        if self.kind == ".parquet":
            try:
                import pyarrow  # noqa: F401
            except ImportError:
                self._fail("Parquet needs pyarrow (pip install pyarrow); or write a .csv")
        p = self.path
        if p.is_dir():
            self._fail("is a folder; give a .csv or .parquet file name")
        if p.exists() and not p.is_file():
            self._fail("is not a regular file (a device or a pipe); give a .csv or .parquet file name")
        folder = p.parent
        if not folder.is_dir():
            self._fail(f"folder {str(folder)!r} does not exist")
        try:  # can a file be made there (the Parquet writer and the first CSV chunk need it)?
            fd, probe = tempfile.mkstemp(dir=folder, prefix=f".{p.name}.", suffix=".probe")
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            self._fail(f"cannot write in folder {str(folder)!r}: {exc.strerror or exc}")
        if p.exists():
            try:
                with open(p, "ab"):
                    pass
            except OSError as exc:
                self._fail(f"cannot write to it: {exc.strerror or exc}")

    def _schema_check(self, cols: list[str], first_line: str) -> None:
        if "key" not in cols or "objective" not in cols or len(set(cols)) != len(cols):
            shown = first_line if len(first_line) <= 80 else first_line[:77] + "..."
            self._fail(f"is not a result file of screen (its first line is {shown!r}; expected the columns "
                       f"{', '.join(self.columns)}); give another file name")
        if set(cols) != set(self.columns):
            self._fail(f"holds rows of another sweep: its columns are ({', '.join(cols)}), this sweep's are "
                       f"({', '.join(self.columns)}); give another file name")

    def read(self):
        """The rows the file holds (None if it does not exist), after dropping a cut last line."""
        if not self.path.exists():
            return None
        return self._read_parquet() if self.kind == ".parquet" else self._read_csv()

    def _read_parquet(self):
        import pandas as pd

        if self.path.stat().st_size == 0:
            return None
        try:
            frame = pd.read_parquet(self.path)
        except Exception as exc:  # pyarrow's ArrowInvalid, OSError, ...: one line, whatever the damage
            self._fail(f"is not a readable Parquet file ({type(exc).__name__}: {str(exc).splitlines()[0][:120]})")
        cols = [str(c) for c in frame.columns]
        self._schema_check(cols, ",".join(cols))
        self.file_columns = cols
        self.frame = frame
        return frame

    def _read_csv(self):
        import pandas as pd

        data = self.path.read_bytes()
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            self._fail(f"is not a CSV text file (byte 0x{data[exc.start]:02x} at offset {exc.start}: binary?); "
                       "give another file name")
        if "\x00" in text:
            self._fail("is not a CSV text file (it holds NUL bytes: binary?); give another file name")
        if "\n" not in text:  # empty, or a header cut short (no row is lost): it is written again
            if not ",".join(self.columns).startswith(text.rstrip("\r")):
                self._schema_check(next(csv.reader([text])), text)
            if text:
                warnings.warn(f"{self.path}: its header was cut short (an interrupted write); it is written "
                              "again", stacklevel=4)
                self._truncate(0)
            return None
        first, _, body = text.partition("\n")
        cols = next(csv.reader([first.rstrip("\r")]), [])
        self._schema_check(cols, first)
        self.file_columns = cols
        if not text.endswith("\n"):  # the last row was cut by an interrupted write: drop it
            end = data.rindex(b"\n") + 1
            warnings.warn(f"{self.path}: its last line was cut short (an interrupted write); dropped it, its "
                          "design is computed again", stacklevel=4)
            self._truncate(end)
            text = data[:end].decode("utf-8")
            first, _, body = text.partition("\n")
        rows, bad = [], []
        k_key, k_obj = cols.index("key"), cols.index("objective")
        for line, row in enumerate(csv.reader(io.StringIO(body, newline="")), start=2):
            ok = len(row) == len(cols) and _KEY.fullmatch(row[k_key]) is not None
            if ok and row[k_obj] not in ("", "nan", "NaN"):
                try:
                    float(row[k_obj])
                except ValueError:
                    ok = False
            (rows if ok else bad).append(row if ok else line)
        buf = io.StringIO(newline="")
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(cols)
        writer.writerows(rows)
        if bad:  # rewritten without them (atomically); the rows kept are their own text, field by field
            shown = ", ".join(map(str, bad[:5])) + (", ..." if len(bad) > 5 else "")
            warnings.warn(f"{self.path}: dropped {len(bad)} malformed row(s) (line {shown}); their designs are "
                          "computed again", stacklevel=4)
            self._replace(buf.getvalue().encode("utf-8"))
        buf.seek(0)
        self.frame = pd.read_csv(buf)
        return self.frame

    def _truncate(self, size: int) -> None:
        with open(self.path, "r+b") as fh:
            fh.truncate(size)
            fh.flush()
            os.fsync(fh.fileno())

    def _replace(self, payload: bytes | None = None, frame=None) -> None:
        """Write ``payload`` (or ``frame`` as Parquet) to a temporary file beside the result and rename
        it over the result: a reader sees the old file or the new one, never half of one."""
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                if frame is not None:
                    frame.to_parquet(fh, index=False)
                else:
                    fh.write(payload)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, self.path)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
        _fsync_dir(self.path.parent)

    def append(self, rows: list[dict]) -> None:
        """Add ``rows`` at once: one CSV write, flushed and fsynced, or a renamed Parquet file."""
        import pandas as pd

        frame = pd.DataFrame(rows).reindex(columns=self.file_columns)
        with _no_interrupt():
            if self.kind == ".parquet":
                whole = frame if self.frame is None else pd.concat([self.frame, frame], ignore_index=True)
                self._replace(frame=whole)
                self.frame = whole
                return
            header = not self.path.exists() or self.path.stat().st_size == 0
            text = frame.to_csv(index=False, header=header, lineterminator="\n")
            with open(self.path, "a", encoding="utf-8", newline="") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())


def saved_rows(out, keys=None) -> int:
    """How many rows a result file holds (of ``keys`` only, if given); 0 if it is missing or unreadable."""
    path = Path(out)
    try:
        if path.suffix.lower() == ".parquet":
            import pandas as pd

            held = pd.read_parquet(path, columns=["key"])["key"]
        else:
            with open(path, encoding="utf-8", newline="") as fh:
                reader = csv.reader(fh)
                cols = next(reader)
                k = cols.index("key")
                held = [row[k] for row in reader if len(row) == len(cols)]
    except Exception:  # noqa: BLE001 - a count for a message, never an error of its own
        return 0
    held = set(held)
    return len(held if keys is None else held & set(keys))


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
    max_designs: int = MAX_DESIGNS,
    library=None,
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
        and their designs skipped.  Checked before any design runs: its folder must be
        writable and an existing file must hold this sweep's columns.
    chunk : int
        Designs per task.
    progress : callable, optional
        Called as ``progress(done, total)`` after every chunk.
    model : {"analytic", "calibrated", "dem"}
        The leading pass (default), the leading pass at the calibrated junction level
        (every junction measured by small DEM runs once, then read from ``library``'s
        cache; the ``DataFrame``'s ``attrs["junction_library"]`` says what was measured when
        it ran in this process), or a DEM run per design (a campaign of a handful of
        designs, seconds to minutes each, through the same executor); the objectives then
        read the DEM's exits (the seed's measure, times from the source's peak).
    library : JunctionLibrary, optional
        The calibrated level's junctions (default: the user cache directory); workers of an
        executor share its disk cache.
    dem_options : dict, optional
        Keyword arguments of :func:`~granular_graph.dem.simulate.simulate` (mode, integrator, ...).
    max_designs : int
        Refuse sweeps of more designs than this (default :data:`MAX_DESIGNS`), before any is made.

    Raises
    ------
    GranularGraphError
        A bad sweep, parameter, objective or ``out`` file, before any design is computed.
    ScreenInterrupted
        On Ctrl-C; the rows finished so far are in ``out``.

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

    if model not in ("analytic", "calibrated", "dem"):
        raise GranularGraphError(f"model must be 'analytic', 'calibrated' or 'dem', got {model!r}")
    if model == "calibrated":
        from .calibration import JunctionLibrary

        if library is None:
            library = JunctionLibrary()
        elif not isinstance(library, JunctionLibrary):
            raise GranularGraphError(f"library must be a JunctionLibrary, got {library!r}")
    if isinstance(objective, str) and objective not in OBJECTIVES:
        raise GranularGraphError(f"objective {objective!r} is unknown; valid: {', '.join(OBJECTIVES)}")
    if not isinstance(objective, str) and not callable(objective):
        raise GranularGraphError(f"objective must be one of {', '.join(OBJECTIVES)} or a function of the result, "
                                 f"got {objective!r}")
    if executor is not None and not isinstance(executor, Executor):
        raise GranularGraphError(f"executor must be a concurrent.futures.Executor (a process pool, a Dask client's "
                                 f"get_executor()) or None, got {executor!r}; the CLI's --executor takes "
                                 "local|processes:N|dask:ADDRESS")
    if dem_options is not None:
        import inspect

        from .dem import simulate as _simulate

        if not isinstance(dem_options, dict):
            raise GranularGraphError(f"dem_options must be a table of simulate()'s keywords, got {dem_options!r}")
        valid = [n for n, prm in inspect.signature(_simulate).parameters.items() if prm.kind is prm.KEYWORD_ONLY]
        for key in dem_options:
            if key not in valid:
                raise GranularGraphError(f"dem_options.{key}: not a keyword of simulate(); valid: {', '.join(valid)}")
    from concurrent.futures import ProcessPoolExecutor

    if isinstance(executor, ProcessPoolExecutor) and not isinstance(objective, str):
        import pickle  # a process pool pickles its tasks (Dask's cloudpickle takes lambdas too)

        try:
            pickle.dumps(objective)
        except Exception as exc:  # a lambda or a local function cannot reach a worker process
            raise GranularGraphError(f"objective {_objective_name(objective)} cannot be sent to the executor's "
                                     f"workers ({type(exc).__name__}): define it at module level, or run without "
                                     "an executor") from None
    if isinstance(chunk, bool) or not (isinstance(chunk, int) and chunk >= 1):
        raise GranularGraphError(f"chunk must be an integer >= 1, got {chunk!r}")
    checks.integer("screen", "max_designs", max_designs, low=1)
    if isinstance(vary, dict):
        designs = design_grid(vary, max_designs=max_designs)
    elif isinstance(vary, (list, tuple)) and all(isinstance(d, dict) for d in vary):
        if len(vary) > max_designs:
            raise SceneError(f"the sweep has {len(vary):,} designs; the limit is {max_designs:,} per run: split it "
                             "(or pass max_designs=)")
        designs = [dict(d) for d in vary]
    else:
        raise GranularGraphError(f"vary must be a table name -> values or a list of designs (tables), got {vary!r}")
    if not designs:
        raise GranularGraphError("the sweep has no designs")
    names = list(designs[0])
    if any(set(d) != set(names) for d in designs):
        raise GranularGraphError(f"every design must set the same parameters ({', '.join(names)})")
    if "amplitude" in names and "striker_velocity" in names:
        raise SceneError("vary names both amplitude and striker_velocity: a source launches one pulse, give one "
                         "of them")
    for name in names:
        if name in ("objective", "key"):
            raise SceneError(f"vary.{name}: the name of a result column; vary a scene parameter")
    result = _ResultFile(out, names + ["objective", "key"]) if out is not None else None  # before any design
    # a row's key names the model and what configures it, so rows of two models never mix in one file
    if model == "analytic":
        tag = _objective_name(objective)
    elif model == "dem":
        tag = repr(("dem", objective, sorted((dem_options or {}).items())))
    else:
        tag = repr(("calibrated", objective, sorted(library.settings.key().items(), key=str)))
    keys = [design_key(_resolve(base, d), tag) for d in designs]
    from .topologies import from_spec

    # A bad base or parameter value fails here, once, naming its key, before anything runs: the first
    # design, and in a grid every list value and range end beside it (each of them a design of the grid).
    probes = [designs[0]]
    if isinstance(vary, dict):
        for name in names:
            spec = vary[name]
            values = [spec["start"], spec["stop"]] if isinstance(spec, dict) else spec
            seen = set()
            for v in values[:256]:
                if repr(v) not in seen:
                    seen.add(repr(v))
                    probes.append({**designs[0], name: float(v) if isinstance(spec, dict) else v})
    for probe in probes:
        from_spec(_resolve(base, probe))
    done = result.read() if result is not None else None
    rows: dict = {}
    if done is not None:
        for rec in done.to_dict("records"):
            rows[rec["key"]] = rec
    have = set(rows)
    todo, queued = [], set(have)
    for d, k in zip(designs, keys):  # a design given twice (the same key) is computed and written once
        if k not in queued:
            queued.add(k)
            todo.append((d, k))
    tasks = [todo[i:i + chunk] for i in range(0, len(todo), chunk)]
    key_set = set(keys)

    def collect(batch):
        fresh = list({r["key"]: r for r in batch if r["key"] not in rows}.values())
        if result is not None and fresh:
            result.append(fresh)  # written before it counts as saved
        for r in fresh:
            rows[r["key"]] = r
        if progress is not None:
            progress(sum(k in rows for k in keys), len(keys))

    futures = []
    try:
        if executor is None:
            for task in tasks:
                collect(evaluate_designs(base, [d for d, _ in task], objective, [k for _, k in task], model,
                                         dem_options, library, limit_threads=False))
        else:
            futures = [executor.submit(evaluate_designs, base, [d for d, _ in task], objective,
                                       [k for _, k in task], model, dem_options, library) for task in tasks]
            for fut in as_completed(futures):
                collect(fut.result())
    except KeyboardInterrupt:
        for fut in futures:
            fut.cancel()
        saved = saved_rows(result.path, key_set) if result is not None else 0  # the file is the truth
        raise ScreenInterrupted(saved, len(keys), result.path if result is not None else None) from None
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise
    missing = [k for k in keys if k not in rows]
    if missing:  # pragma: no cover - an executor that dropped tasks without an error
        raise GranularGraphError(f"{len(missing)} designs were not evaluated; run screen() again to resume")
    frame = pd.DataFrame([rows[k] for k in keys])[names + ["objective", "key"]]
    if model == "calibrated" and executor is None:
        frame.attrs["junction_library"] = library.stats.describe()
    return frame
