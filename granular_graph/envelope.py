r"""Where a fast level's answer is unsafe: per-exit flags, and a bound on the error from measured ones.

Contract
--------
:func:`exit_flags` looks at a finished pass (its compiled scene and leading pulses)
and returns, per exit, the :class:`Flag` of every condition outside the envelope in
which the level (``"theory"`` or ``"calibrated"``) was measured against the DEM, met
on the way to it (its worst junction each), and a bound on the exit's |error|: every
junction's measured baseline and local flags compounded along the paths (the worst
input of a merge), and at least the end-to-end error measured on any exit-level
condition it met.  ``propagate`` computes them on first use
(``ExitRow.flags``, ``ExitRow.expected_error``); :func:`choose_fidelity` compares the
scene's largest bound with a tolerance.  A 3x error never passes in silence.

Measured on 2026-12-15 against the 3d and 2d DEM (``validation/beyond_seed/``: ``levels.py``,
``lineage.py``, ``theory_merge_table.py``; docs/validation.md):

======================  ==============================================  =============  ===========
condition               what                                            theory         calibrated
======================  ==============================================  =============  ===========
``steep_bend``          a bend beyond 60 degrees (local)                7-90 % by      0.1 %
                                                                        angle
``k_way_split``         a split into 3 or more branches (local)         20 %           0.1 %
``mismatch``            chains of beads of impedances > 1.25x apart     7 %            0.1 %
                        (local)
``unequal_merge``       pulses meeting at a merge that the seed's       by angle, s,   --
                        rule does not recombine (local)                 Delta: up to
                                                                        96 %
``steep_response``      a calibrated merge where a 0.1 tau timing       --             36 %
                        error moves the amplitude > 10 % (exit-level)
``compound_merge``      the 3rd calibrated merge of pulses apart in a   --             42 %
                        row: a broad pulse the surfaces did not see
                        (exit-level)
``reflection``          a merge's second pulse >= 1 tau late and below  97 %           97 %
                        0.4 of the first: its reflection runs back up
                        the late chain and down the other branches of
                        its split (exit-level; not modelled)
``uncalibrated``        a merge of 3+ chains (theory kept)              --             not measured
======================  ==============================================  =============  ===========

Baselines per unflagged junction: theory, a corner 4.7 % (the DEM's backed corner
transmits 3.3-4.7 % less than T_C up to 55 degrees), a split 1 %, an equal merge
0.5 %, a merge at the clearance limit (bends below 32.5 degrees) 25 %; calibrated,
0.5 % per junction.  On the 152 exits of the network classes, with these: theory
flags 84, 2 exits have an error above 10 % and above their bound; calibrated flags
65 and misses none, 38 of its flags on exits whose error is below 5 %.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from pathlib import Path

from .compile import CompiledScene, Exit, FanOut, Merge, Source
from .engine import SPEED, unpack_word

__all__ = ["Flag", "exit_flags", "junction_flags", "choose_fidelity", "MEASURED", "FIDELITY_LEVELS"]

FIDELITY_LEVELS = ("theory", "calibrated", "dem")

MEASURED = {
    # condition: {level: largest |error| measured on it (fraction); None: not measured}
    "steep_bend": {"theory": None, "calibrated": 0.001},  # theory: by angle, _STEEP
    "k_way_split": {"theory": 0.20, "calibrated": 0.001},
    "mismatch": {"theory": 0.07, "calibrated": 0.001},
    "unequal_merge": {"theory": 0.685},
    "steep_response": {"calibrated": 0.36},
    "reflection": {"theory": 0.97, "calibrated": 0.97},
    "compound_merge": {"calibrated": 0.42},
    "uncalibrated": {"calibrated": None},
}
"""The measured error of each flagged condition per level (module docstring), rounded up: a bound."""

_STEEP = ((60.0, 0.01), (65.0, 0.075), (70.0, 0.385), (75.0, 0.55), (80.0, 0.74), (85.0, 0.905), (90.0, 1.0))
"""Backed corner, theory against the 2d DEM: |error| at each bend (degrees), rounded up (measured 1.0, 7.0,
38.0, 54.3, 73.7, 90.0 % at 60-85 degrees)."""

_THEORY_MERGE_FILE = Path(__file__).parent / "data" / "theory_merge_error.json"
"""|theory / DEM - 1| of the seed's merge rule per angle over (s, Delta), measured with the junction library
(``validation/beyond_seed/theory_merge_table.py``)."""
_theory_tables: list = []
_FLAG_AT = 0.05  # a junction whose measured error is below this is not flagged
_SLOPE = 1.0  # |d log R / d Delta| per pulse duration above which a calibrated merge hangs on its timing
_OFFSET = (0.1, 2.0)
_COMPOUND_DEPTH = 3  # offset merges in a row before the response is off (measured: 2 in a row, within 5 %)
_EXIT_LEVEL = frozenset({"reflection", "compound_merge", "steep_response", "uncalibrated"})
"""Conditions whose measured error is an exit's (end to end, already compounded): they bound, not multiply."""  # Delta of a calibrated pair whose outgoing pulse is broad (still settling)
_REFLECTION_RATIO = 0.4  # a late pulse below this fraction of the first is overrun by its reflection
_FLAG_AT = 0.05  # a junction whose measured error is below this is not flagged
_SLOPE = 1.0  # |d log R / d Delta| per pulse duration above which a calibrated merge hangs on its timing

# Per-junction baselines, measured (validation/beyond_seed/lineage.py, local errors): the DEM's corner transmits
# 3.3-4.7 % less than T_C up to 55 degrees, its split 0.5-1 % less, an equal merge within 0.5 % -- except at the
# clearance limit (bends of 30 degrees: the chains' first beads touch), where T_M is 24 % high; a calibrated
# junction is within 0.5 % (single junctions 0.1 %, merges on the surfaces' grid 0.3 %).
_CORNER_BIAS, _SPLIT_BIAS, _MERGE_BIAS, _TIGHT_MERGE, _TIGHT_MERGE_DEG = 0.047, 0.01, 0.005, 0.25, 32.5
_CALIBRATED_JUNCTION = 0.005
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

    Examples
    --------
    >>> Flag("node.3.2", "unequal_merge", 0.31, "pulses of 16 and 8 N ...").to_dict()["expected_error"]
    0.31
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
    ``chains`` (``(u, v) -> Pulse``).

    Examples
    --------
    >>> from granular_graph.compile import compile_scene
    >>> from granular_graph.propagation import propagate
    >>> from granular_graph.topologies import focusing
    >>> scene = compile_scene(focusing(2, branch_beads=8, multi_source=True))
    >>> res = propagate(scene)
    >>> flags = junction_flags(scene, {e: p[0] for e, p in res.chains.items()}, "theory")
    >>> sorted({f.condition for fl in flags.values() for f in fl})
    ['unequal_merge']
    """
    out: dict = {n: list(f) for n, f in _static_flags(scene, level).items()}

    def add(node, condition, message, err, junction=None):
        out.setdefault(node, []).append(Flag(node if junction is None else junction, condition, err, message))

    unsettled: dict = {}  # chain -> calibrated merges of pulses apart its leading pulse left, in a row
    for rec in scene.records:
        if isinstance(rec, FanOut) and rec.chain_in in unsettled:
            unsettled.update((o, unsettled[rec.chain_in]) for o in rec.chains_out)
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
        if err is None or err > _FLAG_AT:  # measured within a few % at this level: inside its envelope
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
    if level == "theory" and not (abs(lf1 - lf2) <= 1e-6 and delta <= 0.1):
        # the seed's rule passes the first pulse alone; beyond the reach that is all that happens (s = 0)
        near = delta <= _REACH
        err = _theory_merge_error(math.degrees(max(abs(b) for b in rec.bends)), s_b if near else 0.0,
                                  min(delta, _REACH))
        if err > _FLAG_AT:
            add(rec.node, "unequal_merge",
                f"pulses of {math.exp(lf1):.3g} and {math.exp(lf2):.3g} N meeting {delta:.2f} pulse durations "
                "apart (the seed's rule passes only the first; measured on merges of 30-55 degrees)", err)
    if level == "calibrated" and rec.response is not None and delta <= _REACH:
        surf = rec.response.surfaces[q1]
        lo, hi = (math.log(max(surf.lookup(s_b, max(0.0, delta + h))[0], 1e-300)) for h in (-0.05, 0.05))
        slope = abs(hi - lo) / (min(delta + 0.05, _REACH) - max(0.0, delta - 0.05))
        if _OFFSET[0] <= delta <= _OFFSET[1]:
            depth = 1 + max(unsettled.get(i, 0) for i in rec.chains_in)
            if depth >= _COMPOUND_DEPTH:
                add(rec.node, "compound_merge",
                    f"pulses meeting {delta:.2f} pulse durations apart, the last of {depth} such merges in a row "
                    "(a broad pulse the surfaces, measured with settled pulses, did not see)",
                    MEASURED["compound_merge"]["calibrated"])
            unsettled[rec.chain_out] = depth
        if slope > _SLOPE:
            add(rec.node, "steep_response",
                f"pulses meeting {delta:.2f} pulse durations apart, where the measured response changes by "
                f"{100 * slope / 10:.2g} % per 0.1 pulse duration of timing", MEASURED["steep_response"]["calibrated"])
    if delta >= 1.0 and lf2 < lf1 + math.log(_REFLECTION_RATIO):
        late = scene.edges[rec.chains_in[q2]]
        add(("reflection", late[0], rec.chains_in[q2]), "reflection",
            f"at merge {rec.node!r} the pulse on {late[0]!r} -> {rec.node!r} arrives {delta:.2f} pulse "
            "durations after a pulse 2.5 times its size or more, whose reflection runs back up that chain first (the "
            "passes carry forward pulses only; flagged down the other branches of its split)", MEASURED["reflection"][level],
            junction=rec.node)


def _theory_merge_error(bend_deg: float, s: float, delta: float) -> float:
    """The measured error of the seed's rule at a merge of ``bend_deg``, linear in the angle between the
    measured ones (the nearest measured angle outside them)."""
    if not _theory_tables:
        import json

        from .calibration import MergeSurface

        doc = json.loads(_THEORY_MERGE_FILE.read_text())
        for a in doc["angles_deg"]:
            t = tuple(map(tuple, doc["error"][f"{a:g}"]))
            _theory_tables.append((float(a), MergeSurface(t, t, t)))
    angles = [a for a, _ in _theory_tables]
    k = min(max(bisect_right(angles, bend_deg) - 1, 0), len(angles) - 2)
    (a0, m0), (a1, m1) = _theory_tables[k], _theory_tables[k + 1]
    w = min(max((bend_deg - a0) / (a1 - a0), 0.0), 1.0)
    e0, e1 = m0.lookup(s, delta)[0], m1.lookup(s, delta)[0]  # the surfaces' own interpolation
    return e0 + w * (e1 - e0)


def exit_flags(scene: CompiledScene, chains: dict, level: str) -> dict:
    """``exit -> (flags, bound)``: per exit, for every condition met on its way, its worst junction,
    and the bound on its |error| (the baselines and measured errors of the module docstring, compounded along
    its paths).

    Carried forward through the records in topological order (linear in the scene: a
    paper network of 200 levels has 20,000 merges), so an exit lists at most one flag per
    condition however many junctions on its paths meet it.  The bound multiplies, junction
    by junction, ``1 + e`` of every junction's baseline and flags (the measured errors
    compound: six corners 4 % off give 27 %), taking the worst input of a merge.

    Examples
    --------
    >>> from granular_graph.compile import compile_scene
    >>> from granular_graph.propagation import propagate
    >>> from granular_graph.topologies import corner
    >>> scene = compile_scene(corner(75.0))
    >>> res = propagate(scene)
    >>> (flags, bound), = exit_flags(scene, {e: p[0] for e, p in res.chains.items()}, "theory").values()
    >>> [f.condition for f in flags], round(bound, 2)
    (['steep_bend'], 0.55)
    """
    by_junction = junction_flags(scene, chains, level)
    at: dict = {}
    skip: dict = {}  # reflection flags go down every branch of their split but the late chain
    for node, flags in by_junction.items():
        if isinstance(node, tuple) and len(node) == 3 and node[0] == "reflection":
            at.setdefault(node[1], []).extend(flags)
            for f in flags:
                skip[node[1], id(f)] = node[2]
        else:
            at.setdefault(node, []).extend(flags)
    carried: list = [None] * len(scene.edges)  # per chain: {condition: worst Flag} or None
    bound: list = [0.0] * len(scene.edges)  # per chain: log(1 + bound)
    out = {}
    for rec in scene.records:
        if isinstance(rec, Exit):
            got = carried[rec.chain_in]
            flags = () if not got else tuple(sorted(got.values(), key=lambda f: f.condition))
            end = max((math.inf if f.expected_error is None else f.expected_error for f in flags
                       if f.condition in _EXIT_LEVEL), default=0.0)
            out[rec.node] = (flags, max(math.expm1(bound[rec.chain_in]), end))
            continue
        if isinstance(rec, Source):
            continue
        ins = (rec.chain_in,) if isinstance(rec, FanOut) else rec.chains_in
        outs = rec.chains_out if isinstance(rec, FanOut) else (rec.chain_out,)
        here = [carried[i] for i in ins if carried[i]]
        own = at.get(rec.node, ())
        log_in = max(bound[i] for i in ins) + math.log1p(_baseline(scene, rec, level))
        for o in outs:
            mine = [f for f in own if skip.get((rec.node, id(f))) != o]
            if not mine and len(here) <= 1:
                worst = here[0] if here else None  # shared, never mutated
            else:
                worst = {}
                for f in [f for d in here for f in d.values()] + mine:
                    g = worst.get(f.condition)
                    if g is None or _worse(f, g):
                        worst[f.condition] = f
            carried[o] = worst
            bound[o] = log_in + sum(math.inf if f.expected_error is None else math.log1p(f.expected_error)
                                    for f in mine if f.condition not in _EXIT_LEVEL)
    return out


def _baseline(scene, rec, level) -> float:
    """The |error| of an unflagged junction at ``level`` (module docstring)."""
    if level != "theory":
        return _CALIBRATED_JUNCTION
    if isinstance(rec, FanOut):
        if len(rec.chains_out) > 1:
            return _SPLIT_BIAS
        return _CORNER_BIAS if abs(rec.bends[0]) <= math.radians(60.0) + 1e-9 else 0.0  # steeper: its flag
    return _TIGHT_MERGE if max(abs(b) for b in rec.bends) < math.radians(_TIGHT_MERGE_DEG) else _MERGE_BIAS


def _worse(f: Flag, g: Flag) -> bool:
    fe = math.inf if f.expected_error is None else f.expected_error
    ge = math.inf if g.expected_error is None else g.expected_error
    return fe > ge


def choose_fidelity(bounds: dict, tolerance: float) -> tuple[str, str]:
    """The cheapest level whose bound (``level -> max expected error over the exits``) meets ``tolerance``.

    Examples
    --------
    >>> choose_fidelity({"theory": 0.2, "calibrated": 0.04}, 0.05)
    ('calibrated', 'theory: expected error up to 20 % > 5 %; calibrated: expected error up to 4 % <= 5 %')
    """
    why = []
    for level in ("theory", "calibrated"):
        b = bounds.get(level, math.inf)
        shown = "not measured" if math.isinf(b) else f"up to {100 * b:.3g} %"
        if b <= tolerance:
            why.append(f"{level}: expected error {shown} <= {100 * tolerance:.3g} %")
            return level, "; ".join(why)
        why.append(f"{level}: expected error {shown} > {100 * tolerance:.3g} %")
    return "dem", "; ".join(why) + "; the DEM is the reference"
