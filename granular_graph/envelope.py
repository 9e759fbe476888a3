r"""Where a fast level's answer is unsafe: per-exit flags carrying the measured error.

Contract
--------
:func:`exit_flags` looks at a finished pass (its compiled scene and leading pulses)
and returns, per exit, the :class:`Flag` of every junction on the way to it that
lies outside the envelope in which the chosen level (``"theory"`` or
``"calibrated"``) was measured against the DEM.  Each flag carries the largest
error measured on that condition (``expected_error``, a fraction), so a 3x error
never passes in silence; :func:`expected_error` combines them with the level's
baseline into the bound :func:`choose_fidelity` compares with a tolerance.

Measured on 2026-12-15 against the 3d and 2d DEM (``validation/beyond_seed/levels.py``
and ``lineage.py``; the numbers below are quoted there and in docs/validation.md):

========================  ==========================================  ===========  ===========
condition                 what                                        theory       calibrated
========================  ==========================================  ===========  ===========
``steep_bend``            a bend beyond 60 degrees                    7-90 %       0.1 %
``k_way_split``           a split into 3 or more branches             20 %         0.1 %
``mismatch``              chains of beads of different impedance      7 %          0.1 %
``unequal_merge``         pulses meeting at a merge, not equal and    by (s, D):   (below)
                          coincident (the seed's rule passes one)     up to 95 %
``steep_response``        a calibrated merge where a timing error     --           36 %
                          of 0.1 tau moves the amplitude by > 10 %
``reflection``            a merge's second pulse >= 1 tau late and    96 %         96 %
                          below 0.4 of the first: the reflection runs
                          back up its chain first (not modelled)
``compound_merge``        a calibrated merge pairing pulses apart,    --           42 %
                          one of which left such a merge itself (a
                          broad pulse the surfaces did not measure)
``uncalibrated``          a merge of 3+ chains (theory kept)          --           not measured
========================  ==========================================  ===========  ===========

Baselines (unflagged paths): theory, the DEM's corners transmit 3.5 % less and its
splits 0.5 % less than the seed's coefficients, compounded along the path (the
paper network with 16-bead branches, N = 6: +20.9 %); calibrated, 4 % (the largest
error on an unflagged class: honeycombs with point excitation, 3.7 %).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .compile import CompiledScene, Exit, FanOut, Merge, Source
from .engine import SPEED, unpack_word

__all__ = ["Flag", "exit_flags", "expected_error", "choose_fidelity", "MEASURED", "FIDELITY_LEVELS"]

FIDELITY_LEVELS = ("theory", "calibrated", "dem")

MEASURED = {
    # condition: {level: largest |error| measured on it (fraction); None: not measured}
    "steep_bend": {"theory": None, "calibrated": 0.001},  # theory: by angle, _STEEP
    "k_way_split": {"theory": 0.20, "calibrated": 0.001},
    "mismatch": {"theory": 0.07, "calibrated": 0.001},
    "unequal_merge": {"theory": 0.685},
    "steep_response": {"calibrated": 0.36},
    "reflection": {"theory": 0.96, "calibrated": 0.96},
    "compound_merge": {"calibrated": 0.42},
    "uncalibrated": {"calibrated": None},
}
"""The measured error of each flagged condition per level (module docstring)."""

_STEEP = ((60.0, 0.01), (65.0, 0.07), (70.0, 0.38), (75.0, 0.54), (80.0, 0.74), (85.0, 0.90), (90.0, 1.0))
"""Backed corner, theory against the 2d DEM: |error| at each bend (degrees)."""

_THEORY_MERGE = (  # |theory / DEM - 1| of the seed's rule (the first pulse alone) at a 35-degree merge of
    # 6-bead chains, rows s = F_b / (F_a + F_b) as calibration.S_GRID, columns Delta as DELTA_GRID
    # (measured with the junction library, 2026-12-15; docs/validation.md)
    (0.00, 0.00, 0.00, 0.00, 0.00, 0.00, 0.00, 0.00, 0.00, 0.00, 0.00, 0.00),
    (0.06, 0.05, 0.03, 0.02, 0.01, 0.00, 0.00, 0.00, 0.00, 0.00, 0.00, 0.00),
    (0.18, 0.16, 0.12, 0.07, 0.03, 0.01, 0.00, 0.00, 0.00, 0.00, 0.00, 0.00),
    (0.29, 0.28, 0.24, 0.18, 0.09, 0.03, 0.00, 0.00, 0.00, 0.00, 0.00, 0.00),
    (0.40, 0.39, 0.36, 0.31, 0.21, 0.12, 0.02, 0.00, 0.00, 0.00, 0.00, 0.00),
    (0.50, 0.49, 0.48, 0.44, 0.37, 0.31, 0.16, 0.01, 0.00, 0.00, 0.00, 0.00),
    (0.60, 0.60, 0.59, 0.57, 0.52, 0.50, 0.44, 0.31, 0.00, 0.00, 0.00, 0.00),
    (0.70, 0.70, 0.69, 0.68, 0.66, 0.65, 0.64, 0.59, 0.55, 0.00, 0.00, 0.00),
    (0.80, 0.80, 0.80, 0.79, 0.79, 0.78, 0.78, 0.77, 0.74, 0.70, 0.00, 0.00),
    (0.90, 0.90, 0.90, 0.90, 0.90, 0.90, 0.89, 0.89, 0.89, 0.89, 0.82, 0.00),
    (0.95, 0.95, 0.95, 0.95, 0.95, 0.95, 0.95, 0.95, 0.95, 0.95, 0.95, 0.00),
)
_OFFSET = (0.1, 2.0)  # Delta of a calibrated pair whose outgoing pulse is broad (still settling)
_REFLECTION_RATIO = 0.4  # a late pulse below this fraction of the first is overrun by its reflection
_FLAG_AT = 0.05  # a junction whose measured error is below this is not flagged
_SLOPE = 1.0  # |d log R / d Delta| per pulse duration above which a calibrated merge hangs on its timing

_CORNER_BIAS, _SPLIT_BIAS, _CALIBRATED_BASE = 0.035, 0.005, 0.04
_REACH = 3.0  # pulse durations: pulses further apart do not meet
_MISMATCH = 1.25  # bead impedance ratio beyond which the theory's interface is off by several %


@dataclass(frozen=True)
class Flag:
    """One junction outside the envelope of a level.

    Attributes
    ----------
    junction : hashable
    condition : str
        A key of :data:`MEASURED`.
    expected_error : float or None
        The largest |error| measured on the condition at this level (fraction); None: not measured.
    message : str
    """

    junction: object
    condition: str
    expected_error: float | None
    message: str

    def to_dict(self) -> dict:
        return {"junction": str(self.junction), "condition": self.condition, "expected_error": self.expected_error,
                "message": self.message}


def _steep_error(deg: float) -> float:
    for (a0, e0), (a1, e1) in zip(_STEEP[:-1], _STEEP[1:]):
        if deg <= a1:
            return e0 + (e1 - e0) * max(0.0, deg - a0) / (a1 - a0)
    return 1.0


def _impedance(bead) -> float:
    from .solitary import log_wave_speed

    # m * V(1 N): the momentum a pulse of one force carries, what a junction's collision balances
    return bead.mass * math.exp(log_wave_speed(bead, 0.0))


def junction_flags(scene: CompiledScene, chains: dict, level: str) -> dict:
    """``junction -> [Flag]`` of ``scene`` at ``level`` given the pass's leading pulses
    ``chains`` (``(u, v) -> Pulse``)."""
    out: dict = {n: list(f) for n, f in _static_flags(scene, level).items()}

    def add(node, condition, message, err):
        out.setdefault(node, []).append(Flag(node, condition, err, message))

    unsettled: set = set()  # chains whose leading pulse left a calibrated merge of pulses apart
    for rec in scene.records:
        if isinstance(rec, FanOut) and rec.chain_in in unsettled:
            unsettled.update(rec.chains_out)
        if isinstance(rec, Merge):
            _merge_flags(scene, rec, chains, level, unsettled, add)
    return out


def _static_flags(scene: CompiledScene, level: str) -> dict:
    """The flags that depend on the scene alone (bends, k-way splits, mismatch), once per scene and level."""
    key = ("_static_flags", level)
    cached = scene.__dict__.get(key)
    if cached is not None:
        return cached
    L = scene.__dict__.get("_layout")
    out: dict = {}

    def add(node, condition, message, err):
        out.setdefault(node, []).append(Flag(node, condition, err, message))

    for rec in scene.records:
        if isinstance(rec, FanOut):
            deg = max(abs(math.degrees(b)) for b in rec.bends)
            if deg > 60.0 + 1e-6:
                err = _steep_error(deg) if level == "theory" else MEASURED["steep_bend"][level]
                add(rec.node, "steep_bend", f"a bend of {deg:.4g} degrees (measured up to 60 without loss)", err)
            if len(rec.chains_out) >= 3:
                add(rec.node, "k_way_split", f"a {len(rec.chains_out)}-way split", MEASURED["k_way_split"][level])
        if L is not None and isinstance(rec, (FanOut, Merge)):
            ins = [scene.edges[i] for i in ((rec.chain_in,) if isinstance(rec, FanOut) else rec.chains_in)]
            outs = [scene.edges[o] for o in (rec.chains_out if isinstance(rec, FanOut) else (rec.chain_out,))]
            z = [_impedance(L.edge_bead[e]) for e in ins + outs]
            ratio = max(z) / min(z)
            if ratio > _MISMATCH:
                add(rec.node, "mismatch", f"bead impedances differing {ratio:.3g}-fold", MEASURED["mismatch"][level])
        if isinstance(rec, Merge) and level == "calibrated" and rec.response is None:
            add(rec.node, "uncalibrated", f"a merge of {len(rec.chains_in)} chains keeps the theory's rule", None)
    scene.__dict__[key] = {n: tuple(f) for n, f in out.items()}
    return scene.__dict__[key]


def _merge_flags(scene, rec, chains, level, unsettled, add) -> None:
    """The flags of one merge, from the leading pulses that reach it."""
    arr = sorted((chains[scene.edges[i]].t_end, -chains[scene.edges[i]].log_amplitude, q)
                 for q, i in enumerate(rec.chains_in))
    (t1, m1, q1), (t2, m2, q2) = arr[0], arr[1]
    lf1, lf2 = -m1, -m2
    tau = math.exp(scene.log_duration[rec.chains_in[q1]] - SPEED * lf1)
    delta = (t2 - t1) / tau
    s_b = 1.0 / (1.0 + math.exp(lf1 - lf2))
    if level == "theory" and delta <= _REACH and not (abs(lf1 - lf2) <= 1e-6 and delta <= 0.1):
        err = _table(_THEORY_MERGE, s_b, delta)
        if err > _FLAG_AT:
            add(rec.node, "unequal_merge",
                f"pulses of {math.exp(lf1):.3g} and {math.exp(lf2):.3g} N meeting {delta:.2f} pulse durations "
                "apart (the seed's rule passes only the first)", err)
    if level == "calibrated" and rec.response is not None and delta <= _REACH:
        surf = rec.response.surfaces[q1]
        lo, hi = (math.log(max(surf.lookup(s_b, max(0.0, delta + h))[0], 1e-300)) for h in (-0.05, 0.05))
        slope = abs(hi - lo) / (min(delta + 0.05, _REACH) - max(0.0, delta - 0.05))
        if _OFFSET[0] <= delta <= _OFFSET[1]:
            if any(i in unsettled for i in rec.chains_in):
                add(rec.node, "compound_merge",
                    f"pulses meeting {delta:.2f} pulse durations apart, one of them the broad pulse of an "
                    "earlier merge of pulses apart", MEASURED["compound_merge"]["calibrated"])
            unsettled.add(rec.chain_out)
        if slope > _SLOPE:
            add(rec.node, "steep_response",
                f"pulses meeting {delta:.2f} pulse durations apart, where the measured response changes by "
                f"{100 * slope / 10:.2g} % per 0.1 pulse duration of timing", MEASURED["steep_response"]["calibrated"])
    if delta >= 1.0 and lf2 < lf1 + math.log(_REFLECTION_RATIO):
        late = scene.edges[rec.chains_in[q2]]
        add(("reflection", late[0]), "reflection",
            f"at merge {rec.node!r} the pulse on {late[0]!r} -> {rec.node!r} arrives {delta:.2f} pulse "
            "durations after a pulse 2.5 times its size or more, whose reflection runs back up that chain first (the "
            "passes carry forward pulses only)", MEASURED["reflection"][level])


_TABLES: dict = {}


def _table(t, s: float, delta: float) -> float:
    surface = _TABLES.get(id(t))
    if surface is None:
        from .calibration import MergeSurface

        surface = _TABLES[id(t)] = MergeSurface(t, t, t)
    return surface.lookup(s, delta)[0]  # the surfaces' own interpolation, on this table


def exit_flags(scene: CompiledScene, chains: dict, level: str) -> dict:
    """``exit -> tuple of Flag``: per exit, for every condition met on its way, its worst junction.

    Carried forward through the records in topological order (linear in the scene: a
    paper network of 200 levels has 20,000 merges), so an exit lists at most one flag per
    condition however many junctions on its paths meet it.
    """
    by_junction = junction_flags(scene, chains, level)
    if not by_junction:
        return {rec.node: () for rec in scene.exits}
    at: dict = {}
    for node, flags in by_junction.items():
        start = node[1] if isinstance(node, tuple) and len(node) == 2 and node[0] == "reflection" else node
        at.setdefault(start, []).extend(flags)
    carried: list = [None] * len(scene.edges)  # per chain: {condition: worst Flag} or None
    out = {}
    for rec in scene.records:
        if isinstance(rec, Exit):
            got = carried[rec.chain_in]
            out[rec.node] = () if not got else tuple(sorted(got.values(), key=lambda f: f.condition))
            continue
        ins = () if isinstance(rec, Source) else (rec.chain_in,) if isinstance(rec, FanOut) else rec.chains_in
        here = [carried[i] for i in ins if carried[i]]
        own = at.get(rec.node, ())
        if not own and len(here) <= 1:
            worst = here[0] if here else None  # shared, never mutated
        else:
            worst = {}
            for f in [f for d in here for f in d.values()] + list(own):
                g = worst.get(f.condition)
                if g is None or _worse(f, g):
                    worst[f.condition] = f
        for o in (rec.chains_out if isinstance(rec, FanOut) else (rec.chain_out,)):
            carried[o] = worst
    return out


def _worse(f: Flag, g: Flag) -> bool:
    fe = math.inf if f.expected_error is None else f.expected_error
    ge = math.inf if g.expected_error is None else g.expected_error
    return fe > ge


def expected_error(level: str, word, flags) -> float:
    """The bound on |error| of one exit at ``level``: its baseline and its flags' measured errors
    (``inf`` where a flag's error was not measured)."""
    if level == "dem":
        return 0.0
    if level == "theory":
        s, c, _ = unpack_word(word) if isinstance(word, int) else word
        base = (1 + _CORNER_BIAS) ** c * (1 + _SPLIT_BIAS) ** s - 1
    else:
        base = _CALIBRATED_BASE
    worst = base
    for f in flags:
        worst = max(worst, math.inf if f.expected_error is None else f.expected_error)
    return worst


def choose_fidelity(bounds: dict, tolerance: float) -> tuple[str, str]:
    """The cheapest level whose bound (``level -> max expected error over the exits``) meets ``tolerance``.

    Examples
    --------
    >>> choose_fidelity({"theory": 0.2, "calibrated": 0.04}, 0.05)
    ('calibrated', 'theory: expected error up to 20 % > 5 %; calibrated: up to 4 % <= 5 %')
    """
    why = []
    for level in ("theory", "calibrated"):
        b = bounds.get(level, math.inf)
        shown = "not measured" if math.isinf(b) else f"up to {100 * b:.3g} %"
        if b <= tolerance:
            why.append(f"{level}: {shown} <= {100 * tolerance:.3g} %")
            return level, "; ".join(why)
        why.append(f"{level}: expected error {shown} > {100 * tolerance:.3g} %")
    return "dem", "; ".join(why) + "; the DEM is the reference"
