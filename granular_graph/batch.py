"""The leading-pulse pass over numpy arrays: one topology, a batch of designs.

Contract
--------
:func:`stack` takes compiled scenes (:func:`~granular_graph.propagation.compile_scene`)
that share one topology -- the same nodes, kinds and chains, in the same
order -- and may differ in everything else: positions (hence chain lengths and
bends), bead materials and sizes, and excitations.  :func:`propagate_batch`
then runs the leading-only pass of :func:`~granular_graph.propagation.propagate`
on all of them at once, optionally under a batch of incident amplitudes.

The arithmetic is the scalar pass's, step for step, on arrays: a chain's
travel time ``exp(log L - c - log F / 6)``; splits and corners add their log
coefficients; at a merge of two chains the leading pulses recombine, element
by element, when they are equal (``|log F1 - log F2| <= amplitude_rtol``),
coincide (within ``merge_window`` pulse durations of the first) and the
recombination table of that design admits both; otherwise the first arrival
goes on through its own corner.  The result is identical to the scalar pass
(tests compare them design by design, including designs on both sides of the
recombination / corner-fallback switch).  Merges of more than two chains are
left to the scalar pass.

Examples
--------
>>> import numpy as np
>>> from granular_graph.topologies import paper_network
>>> from granular_graph.propagation import compile_scene
>>> batch = stack([compile_scene(paper_network(4, alpha_deg=a)) for a in (30.0, 35.0, 40.0)])
>>> res = propagate_batch(batch, amplitude=np.array([48.7, 48.7, 48.7]))
>>> res.exit_names[2], np.round(res.amplitude[:, 2], 3).tolist()
('exit.2', [12.958, 12.152, 10.927])
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import GranularGraphError
from .propagation import DEFAULT_STRIKER_VELOCITY, CompiledScene
from .solitary import striker_amplitude

__all__ = ["SceneBatch", "BatchResult", "stack", "propagate_batch"]


@dataclass(frozen=True)
class SceneBatch:
    """Compiled scenes of one topology as arrays with a leading batch axis (B designs).

    Attributes
    ----------
    template : CompiledScene
        The first scene (node ids, kinds, order).
    log_length, log_speed, log_width : ndarray, shape (B, E)
    ops : tuple
        Per node in topological order, ``(kind, data)`` with the per-design
        coefficient arrays of that junction.
    incident : ndarray, shape (B, n_sources)
        log of each source's own incident amplitude (its ``amplitude``, or its
        striker converted, or the 0.44 m/s default).
    t0 : ndarray, shape (B, n_sources)
        Start times of the sources.
    """

    template: CompiledScene
    log_length: np.ndarray
    log_speed: np.ndarray
    log_width: np.ndarray
    ops: tuple
    incident: np.ndarray
    t0: np.ndarray

    @property
    def size(self) -> int:
        return self.log_length.shape[0]


@dataclass(frozen=True)
class BatchResult:
    """Leading pulse at every exit of every design.

    Attributes
    ----------
    exit_names : tuple
        Exit node ids, in the graph's node order (the columns below).
    log_amplitude, time : ndarray, shape (B, X)
    words : ndarray of int, shape (B, X, 3)
        Counts of splits, corners and recombinations on each leading path.
    """

    exit_names: tuple
    log_amplitude: np.ndarray
    time: np.ndarray
    words: np.ndarray

    @property
    def amplitude(self) -> np.ndarray:
        return np.exp(self.log_amplitude)


def _signature(scene: CompiledScene):
    """What must agree for scenes to share one topology."""
    out = []
    for n, kind, payload in scene.steps:
        if kind == "source":
            out.append((n, kind, payload[0]))
        elif kind == "corner":
            out.append((n, kind, payload[0], payload[1]))
        elif kind == "split":
            out.append((n, kind, payload[0], tuple(o for o, _ in payload[1])))
        elif kind == "merge":
            out.append((n, kind, tuple(inp[0] for inp in payload[0]), payload[1]))
        else:
            out.append((n, kind, payload[0]))
    return scene.edges, tuple(out)


def _source_log_amplitude(payload) -> float:
    _, amp, v, _, bead = payload
    if amp is not None:
        return math.log(amp)
    return math.log(striker_amplitude(bead, DEFAULT_STRIKER_VELOCITY if v is None else v))


def stack(scenes) -> SceneBatch:
    """Stack compiled scenes of one topology into a :class:`SceneBatch`.

    Raises
    ------
    GranularGraphError
        If the scenes do not share one topology, or a merge has more than two chains.
    """
    scenes = list(scenes)
    if not scenes:
        raise GranularGraphError("stack needs at least one compiled scene")
    sig = _signature(scenes[0])
    for k, sc in enumerate(scenes[1:], start=1):
        if not isinstance(sc, CompiledScene) or _signature(sc) != sig:
            raise GranularGraphError(
                f"scene {k} of the batch has another topology than scene 0 (nodes, kinds and chains "
                "must agree); batch designs of one topology only"
            )
    ops = []
    for q, (n, kind, payload) in enumerate(scenes[0].steps):
        per = [sc.steps[q][2] for sc in scenes]
        if kind == "source":
            ops.append(("source", (payload[0],)))
        elif kind == "corner":
            ops.append(("corner", (payload[0], payload[1], np.array([p[2] for p in per]))))
        elif kind == "split":
            outs = tuple(o for o, _ in payload[1])
            lt = np.array([[lt for _, lt in p[1]] for p in per])  # (B, k)
            ops.append(("split", (payload[0], outs, lt)))
        elif kind == "merge":
            inputs = payload[0]
            if len(inputs) != 2:
                raise GranularGraphError(
                    f"merge {n!r} has {len(inputs)} incoming chains; the batched pass handles merges of two "
                    "(use propagate() for this scene)"
                )
            fallback = np.array([[inp[1] for inp in p[0]] for p in per])  # (B, 2)
            rec = [p[2][0b11] for p in per]
            lt = np.array([r[0] if r[0] is not None and r[1] == 0b11 else np.nan for r in rec])
            ops.append(("merge", ((inputs[0][0], inputs[1][0]), payload[1], fallback, lt)))
        else:
            ops.append(("exit", (payload[0], n)))
    srcs = [q for q, (_, kind, _) in enumerate(scenes[0].steps) if kind == "source"]
    incident = np.array([[_source_log_amplitude(sc.steps[q][2]) for q in srcs] for sc in scenes])
    t0 = np.array([[sc.steps[q][2][3] for q in srcs] for sc in scenes])
    return SceneBatch(
        template=scenes[0],
        log_length=np.array([sc.log_length for sc in scenes]),
        log_speed=np.array([sc.log_speed for sc in scenes]),
        log_width=np.array([sc.log_width for sc in scenes]),
        ops=tuple(ops),
        incident=incident,
        t0=t0,
    )


def propagate_batch(
    batch: SceneBatch,
    *,
    amplitude=None,
    amplitude_rtol: float = 1e-6,
    merge_window: float = 0.1,
    chunk: int = 4096,
) -> BatchResult:
    """The leading-only pass on every design of ``batch`` at once.

    Parameters
    ----------
    batch : SceneBatch
        From :func:`stack`.
    amplitude : float or ndarray of shape (B,) or (M,), optional
        Incident particle force (N) at every source, overriding the scenes' own.
        An array of length M != B runs every design under every amplitude
        (M * B results, row ``m * B + b``).
    amplitude_rtol, merge_window : float
        As in :func:`~granular_graph.propagation.propagate`.
    chunk : int
        Designs evaluated together (a few thousand keep the work arrays in cache).

    Returns
    -------
    BatchResult
    """
    n_src = batch.incident.shape[1]
    if amplitude is None:
        design = np.arange(batch.size)
        log_inc = batch.incident
    else:
        a = np.asarray(amplitude, dtype=float)
        if not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise GranularGraphError("propagate_batch: amplitude must be finite numbers > 0 (N)")
        if a.ndim == 0:
            design = np.arange(batch.size)
            log_inc = np.full((batch.size, n_src), math.log(float(a)))
        elif len(a) == batch.size:
            design = np.arange(batch.size)
            log_inc = np.repeat(np.log(a)[:, None], n_src, axis=1)
        else:  # every design under every amplitude
            design = np.tile(np.arange(batch.size), len(a))
            log_inc = np.repeat(np.log(a), batch.size)[:, None] * np.ones((1, n_src))
    rows = len(design)
    if rows > batch.size and not np.any(batch.t0):
        # Hertz chains are scale-free: with every source starting at t = 0, an incident amplitude
        # k times larger gives every amplitude k times larger and every time k^(-1/6) times
        # shorter, with the same merge decisions.  So each design runs once and the other
        # amplitudes follow exactly, by broadcasting.
        ref = _result(batch, *_run_chunks(batch, np.arange(batch.size), log_inc[: batch.size],
                                          amplitude_rtol, merge_window, chunk))
        shift = np.log(a) - log_inc[0, 0]  # log(a_m / a_0)
        m, b, x = len(a), batch.size, len(ref.exit_names)
        lf = (ref.log_amplitude[None] + shift[:, None, None]).reshape(m * b, x)
        t = (ref.time[None] * np.exp(-shift / 6.0)[:, None, None]).reshape(m * b, x)
        w = np.broadcast_to(ref.words[None], (m, b, x, 3)).reshape(m * b, x, 3)
        return BatchResult(ref.exit_names, lf, t, w)
    return _result(batch, *_run_chunks(batch, design, log_inc, amplitude_rtol, merge_window, chunk))


def _run_chunks(batch, design, log_inc, amplitude_rtol, merge_window, chunk):
    parts = [_run(batch, design[k:k + chunk], log_inc[k:k + chunk], amplitude_rtol, merge_window)
             for k in range(0, len(design), chunk)]
    return (parts[0][0], np.concatenate([p[1] for p in parts]), np.concatenate([p[2] for p in parts]),
            np.concatenate([p[3] for p in parts]))


def _result(batch, names, lf, t, w) -> BatchResult:
    order = {n: k for k, n in enumerate(batch.template.graph)}
    perm = sorted(range(len(names)), key=lambda k: order[names[k]])
    return BatchResult(exit_names=tuple(names[k] for k in perm), log_amplitude=lf[:, perm], time=t[:, perm],
                       words=w[:, perm])


def _run(batch, design, log_inc, amplitude_rtol, merge_window):
    """One chunk of designs (indices ``design``) with their incident log amplitudes."""
    B = len(design)
    # Chain-major (E, B) arrays: every step reads and writes whole contiguous rows.
    travel = (batch.log_length[design] - batch.log_speed[design]).T.copy()  # log(L / V at 1 N)
    log_speed = batch.log_speed[design].T.copy()
    log_width = batch.log_width[design].T.copy()
    t0 = batch.t0[design]
    E = travel.shape[0]
    lf = np.empty((E, B))  # leading pulse leaving each chain: log F, start time, word
    ts = np.empty((E, B))
    word = np.zeros((E, 3, B), dtype=np.int16)
    names, out_lf, out_t, out_w = [], [], [], []
    k_src = 0

    def arrive(i):
        return lf[i], ts[i] + np.exp(travel[i] - lf[i] / 6.0), word[i]

    for kind, data in batch.ops:
        if kind == "source":
            (o,) = data
            lf[o] = log_inc[:, k_src]
            ts[o] = t0[:, k_src]
            word[o] = 0
            k_src += 1
        elif kind == "corner":
            i, o, lt = data
            f, t, w = arrive(i)
            lf[o], ts[o] = f + lt[design], t
            word[o] = w
            word[o, 1] += 1
        elif kind == "split":
            i, outs, lt = data
            f, t, w = arrive(i)
            for j, o in enumerate(outs):
                lf[o], ts[o] = f + lt[design, j], t
                word[o] = w
                word[o, 0] += 1
        elif kind == "merge":
            (i0, i1), o, fallback, lt = data
            f0, t0_, w0 = arrive(i0)
            f1, t1_, w1 = arrive(i1)
            # The scalar pass's event order: earlier first, then the larger, then the word.
            first0 = (t0_ < t1_) | ((t0_ == t1_) & ((f0 > f1) | ((f0 == f1) & _word_le(w0, w1))))
            fa, ta = np.where(first0, f0, f1), np.where(first0, t0_, t1_)
            fb, tb = np.where(first0, f1, f0), np.where(first0, t1_, t0_)
            width = np.where(first0, log_width[i0] - log_speed[i0], log_width[i1] - log_speed[i1])
            window = merge_window * np.exp(width - fa / 6.0)
            lt_d = lt[design]
            rec = (tb - ta <= window) & (np.abs(fb - fa) <= amplitude_rtol) & np.isfinite(lt_d)
            fb_ = np.where(first0, fallback[design, 0], fallback[design, 1])
            lf[o] = np.where(rec, fa + np.nan_to_num(lt_d), fa + fb_)
            ts[o] = np.where(rec, tb, ta)
            word[o] = np.where(first0, w0, w1)
            word[o, 2] += rec
            word[o, 1] += ~rec
        else:
            i, n = data
            f, t, w = arrive(i)
            names.append(n)
            out_lf.append(f.copy())
            out_t.append(t)
            out_w.append(w.T.copy())
    return names, np.stack(out_lf, axis=1), np.stack(out_t, axis=1), np.stack(out_w, axis=1)


def _word_le(a, b):
    """Element-wise lexicographic a <= b of (3, B) words."""
    lt = np.zeros(a.shape[1], dtype=bool)
    eq = np.ones(a.shape[1], dtype=bool)
    for c in range(3):
        lt |= eq & (a[c] < b[c])
        eq &= a[c] == b[c]
    return lt | eq
