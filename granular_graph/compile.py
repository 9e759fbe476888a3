r"""The compiled scene: a validated graph as typed records, the only input of every pass.

Contract
--------
:func:`compile_scene` validates a scene and turns it into a
:class:`CompiledScene`: per chain, the logs of its length, of its beads' speed
offset and of its pulse width; per node, in topological order, one record whose
type is the node kind's role in :data:`~granular_graph.network.NODE_KINDS`:

* :class:`Source` -- the chain it feeds, its bead and its own excitation;
* :class:`FanOut` -- one chain in, ``k >= 1`` chains out, each with its signed
  bend and log transmission coefficient (a corner is the one-branch fan-out,
  as the collision equations say);
* :class:`Merge` -- ``k >= 2`` chains in, one out: the bends of the incoming
  chains, the corner-fallback coefficient of each and the recombination table;
* :class:`Exit` -- the chain that ends there, its position and ``r``.

The leading-pass engine (:mod:`granular_graph.engine`), the trailing-train pass
(:func:`~granular_graph.propagation.propagate`), the batched and lattice passes,
screening and the symbolic per-exit forms all read these records by name; no
positional format is shared between modules.

Coefficients are computed for exactly the junctions the scene holds, each
distinct (bends, beads) once: junctions of a lattice share their bends, and
bends that agree to 1e-12 rad (round-off of the positions; mirror branches)
are given one value, so mirror paths stay bit-identical.

Examples
--------
>>> import math
>>> from granular_graph.topologies import y_split
>>> scene = compile_scene(y_split(35.0))
>>> [type(r).__name__ for r in scene.records]
['Source', 'FanOut', 'Exit', 'Exit']
>>> fan = scene.records[1]
>>> fan.node, [scene.edges[o] for o in fan.chains_out], [round(math.degrees(b), 9) for b in fan.bends]
('split', [('split', 'exit.upper'), ('split', 'exit.lower')], [35.0, -35.0])
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, fields, replace
from functools import cached_property

import networkx as nx

from . import coefficients as coef
from .errors import GranularGraphError, UnsupportedJunctionError
from .materials import Bead
from .network import NODE_KINDS, Layout, validated_layout
from .solitary import log_wave_speed, pulse_width

__all__ = ["Source", "FanOut", "Merge", "Exit", "Recombination", "CompiledScene", "compile_scene", "calibrated",
           "with_bends", "COEFFICIENT_LEVELS",
           "MAX_TABULATED_INPUTS"]

MAX_TABULATED_INPUTS = 6
"""Merges with up to this many chains get their recombination table filled at compile time."""

_MIRROR_TOL = 1e-12  # rad: bends closer than this are one bend (round-off of the positions)


@dataclass(frozen=True)
class Source:
    """A source: the chain it feeds and the excitation it carries itself.

    Attributes
    ----------
    node : hashable
    chain_out : int
        Index of its chain in ``CompiledScene.edges``.
    bead : Bead
        The bead of that chain (what a striker hits).
    amplitude, striker_velocity : float or None
        The node's own ``amplitude`` (N) / ``striker_velocity`` (m/s), if set.
    time : float
        When its pulse leaves the source bead (s).
    """

    node: object
    chain_out: int
    bead: Bead
    amplitude: float | None
    striker_velocity: float | None
    time: float


@dataclass(frozen=True)
class FanOut:
    """One chain in, ``k >= 1`` chains out (a split, or a corner when ``k == 1``).

    Attributes
    ----------
    node : hashable
    kind : str
        The node's kind (``"split"`` or ``"corner"``).
    chain_in : int
    chains_out : tuple of int
    bends : tuple of float
        Signed turn (rad, counter-clockwise positive) from the incoming chain to each
        outgoing one.
    log_coefficients : tuple of float
        Natural log of each branch's transmission coefficient.
    """

    node: object
    kind: str
    chain_in: int
    chains_out: tuple
    bends: tuple
    log_coefficients: tuple

    @property
    def word_index(self) -> int:
        """Which count of the path word the junction adds to: 0 (a split) or 1 (a corner)."""
        return 1 if len(self.chains_out) == 1 else 0


@dataclass(frozen=True)
class Merge:
    """``k >= 2`` chains in, one out.

    Attributes
    ----------
    node : hashable
    chains_in : tuple of int
    chain_out : int
    bends : tuple of float
        Turn (rad) from each incoming chain to the outgoing one (its magnitude
        matters; the sign is that of the positions).
    log_fallback : tuple of float
        Log coefficient of each incoming chain passing alone, as through a corner
        of its own bend ("corner fallback").
    table : Recombination
        ``bit mask of incoming positions -> (log T or None, mask of those taking part)``.
    response : MergeResponse or None
        The DEM-calibrated response (:mod:`granular_graph.calibration`) that replaces the
        table and the fallback at the ``"calibrated"`` level; None at the ``"theory"`` level.
    """

    node: object
    chains_in: tuple
    chain_out: int
    bends: tuple
    log_fallback: tuple
    table: "Recombination"
    response: object = None


@dataclass(frozen=True)
class Exit:
    """An exit: the chain that ends there.

    Attributes
    ----------
    node : hashable
    chain_in : int
    pos : tuple of float
    r : float or None
        The builder's normalised distance to the middle axis.
    """

    node: object
    chain_in: int
    pos: tuple
    r: float | None


class Recombination(dict):
    """``bit mask of input positions -> (log T, bit mask of those taking part)`` of one merge.

    Filled at compile time for merges of up to :data:`MAX_TABULATED_INPUTS`
    chains, on demand beyond.  Chains whose impulse would be <= 0 are dropped one
    by one (the one with the smallest impulse first) until every remaining chain
    pushes; with fewer than two left the subset does not recombine (log T None,
    mask 0).

    Examples
    --------
    >>> import math
    >>> t = Recombination((math.radians(35), math.radians(35)))
    >>> lt, mask = t[0b11]
    >>> round(math.exp(lt), 6), mask
    (1.496238, 3)
    """

    def __init__(self, bends, beads=None, bead_out=None):  # beads None: one bead kind
        super().__init__()
        self.bends, self._beads, self._out = tuple(bends), beads, bead_out
        k = len(self.bends)
        if k <= MAX_TABULATED_INPUTS:
            for size in range(2, k + 1):
                for subset in itertools.combinations(range(k), size):
                    self[sum(1 << q for q in subset)]

    def __missing__(self, mask):
        active = [q for q in range(len(self.bends)) if mask >> q & 1]
        while len(active) >= 2:
            bends = [self.bends[k] for k in active]
            beads = None if self._beads is None else [self._beads[k] for k in active]
            try:
                lt = coef.log_merge_coefficient(bends, incoming=beads, outgoing=self._out)
            except UnsupportedJunctionError:
                if beads is None:
                    impulses = coef.merge_impulses(bends)
                else:
                    a = [math.exp(coef.log_prefactor(bd) - coef.log_prefactor(beads[0])) for bd in beads]
                    impulses = coef.merge_impulses(bends, [bd.mass / self._out.mass for bd in beads], a)
                del active[min(range(len(active)), key=lambda q: impulses[q])]
                continue
            self[mask] = (lt, sum(1 << q for q in active))
            return self[mask]
        self[mask] = (None, 0)
        return self[mask]


@dataclass(frozen=True)
class CompiledScene:
    """A validated scene as typed records, for repeated passes.

    Build it with :func:`compile_scene`; every pass accepts it in place of the
    graph and then skips validation and geometry.

    Attributes
    ----------
    graph : networkx.DiGraph
        The scene it was compiled from (node ids, positions, node order).
    edges : tuple
        ``(u, v)`` of chain i.
    log_length, log_speed, log_width : tuple of float
        Per chain: log of its junction distance (m), the offset c_i in
        ``log V = c_i + HERTZ.speed_exponent * log F`` of its beads, and log of its pulse width (m).
    records : tuple
        One :class:`Source`, :class:`FanOut`, :class:`Merge` or :class:`Exit` per node,
        in topological order.
    from_positions : bool
        False for a scene from :func:`with_bends`, whose bends are not those of its positions.
    coefficients : str
        The level of its junction numbers: ``"theory"`` (the seed's quasi-particle rules) or
        ``"calibrated"`` (measured by the DEM, :mod:`granular_graph.calibration`).
    calibration : SceneCalibration or None
        At the calibrated level, what was measured (and which junctions kept the theory).
    """

    graph: nx.DiGraph
    edges: tuple
    log_length: tuple
    log_speed: tuple
    log_width: tuple
    records: tuple
    from_positions: bool = True
    coefficients: str = "theory"
    calibration: object = None

    # Derived values are cached in the instance (functools.cached_property writes past the frozen
    # __setattr__); they are not fields, so dataclasses.replace() never carries them to another scene.
    @cached_property
    def bends(self) -> dict:
        """``junction -> {chain (u, v): bend (rad)}`` of every split, corner and merge.

        Keyed by every branch of a fan-out (signed) and every incoming chain of a merge.
        """
        out = {}
        for r in self.records:
            if isinstance(r, FanOut):
                out[r.node] = {self.edges[o]: b for o, b in zip(r.chains_out, r.bends)}
            elif isinstance(r, Merge):
                out[r.node] = {self.edges[i]: b for i, b in zip(r.chains_in, r.bends)}
        return out

    @cached_property
    def _by_type(self) -> dict:
        return {}

    def records_of(self, kind) -> tuple:
        """The records of one type (``Source``, ``FanOut``, ``Merge`` or ``Exit``), in topological order."""
        if kind not in self._by_type:
            self._by_type[kind] = tuple(r for r in self.records if isinstance(r, kind))
        return self._by_type[kind]

    @property
    def sources(self) -> tuple:
        """The :class:`Source` records."""
        return self.records_of(Source)

    @property
    def exits(self) -> tuple:
        """The :class:`Exit` records."""
        return self.records_of(Exit)

    @cached_property
    def log_travel(self) -> tuple:
        """Per chain ``log L - c``: the log of its travel time at 1 N (s)."""
        return tuple(a - b for a, b in zip(self.log_length, self.log_speed))

    @cached_property
    def log_duration(self) -> tuple:
        """Per chain ``log width - c``: the log of its pulse duration at 1 N (s)."""
        return tuple(a - b for a, b in zip(self.log_width, self.log_speed))

    @cached_property
    def _topology(self) -> tuple:
        return self.edges, tuple((type(r).__name__, r.node) + tuple(getattr(r, f) for f in _CHAIN_FIELDS[type(r)])
                                 for r in self.records)

    def topology(self) -> tuple:
        """What scenes of one topology share: the chains and, per record, its type, node and chain ids."""
        return self._topology


_CHAIN_FIELDS = {t: tuple(f.name for f in fields(t) if f.name.startswith("chain")) for t in (Source, FanOut, Merge, Exit)}


COEFFICIENT_LEVELS = ("theory", "calibrated")
"""The junction levels of :func:`compile_scene`."""


def compile_scene(G: nx.DiGraph, coefficients: str = "theory", library=None) -> CompiledScene:
    """Validate ``G`` and turn it into a :class:`CompiledScene`.

    Parameters
    ----------
    G : networkx.DiGraph
    coefficients : {"theory", "calibrated"}
        ``"theory"``: the seed's quasi-particle coefficients and merge rule (the default,
        for reproducing the seed).  ``"calibrated"``: every fan-out's coefficients and
        every two-input merge's response measured by small DEM runs of that junction
        (:func:`granular_graph.calibration.calibrate_scene`); merges of more chains keep
        the theory.
    library : JunctionLibrary, optional
        Where calibrated junctions are kept (default: a
        :class:`~granular_graph.calibration.JunctionLibrary` on the user cache directory).

    Raises
    ------
    GranularGraphError
        From validation, or :class:`~granular_graph.errors.UnsupportedJunctionError`
        naming a split one of whose branches would receive no impulse.

    Examples
    --------
    >>> from granular_graph.topologies import paper_network
    >>> scene = compile_scene(paper_network(2))
    >>> [type(r).__name__ for r in scene.records].count("Merge")
    1
    """
    if coefficients not in COEFFICIENT_LEVELS:
        raise GranularGraphError(f"coefficients must be one of {', '.join(map(repr, COEFFICIENT_LEVELS))}, "
                                 f"got {coefficients!r}")
    scene = _Compiler(G, validated_layout(G)).scene()
    if coefficients == "theory":
        return scene  # (a library is only read at the calibrated level)
    return calibrated(scene, library)


def calibrated(scene: CompiledScene, library=None) -> CompiledScene:
    """``scene`` at the calibrated level: its junctions' numbers measured by the DEM (see :func:`compile_scene`)."""
    from .calibration import JunctionLibrary, calibrate_scene

    if library is None:
        library = JunctionLibrary()
    elif not isinstance(library, JunctionLibrary):
        raise GranularGraphError(f"library must be a JunctionLibrary, got {library!r}")
    cal = calibrate_scene(scene.graph, library, scene.__dict__.get("_layout"))
    records = []
    for r in scene.records:
        if isinstance(r, FanOut):
            got = cal.fan_out[r.node]
            r = replace(r, log_coefficients=tuple(got[scene.edges[o]] for o in r.chains_out))
        elif isinstance(r, Merge) and r.node in cal.merge:
            # both list a merge's inputs in the layout's predecessor order, so the surfaces line up
            r = replace(r, response=cal.merge[r.node])
        records.append(r)
    out = replace(scene, records=tuple(records), coefficients="calibrated", calibration=cal)
    out.__dict__["_layout"] = scene.__dict__.get("_layout")
    return out


def with_bends(scene: CompiledScene, bends: dict) -> CompiledScene:
    """The same chains, beads and excitations at other bends: a hypothetical scene for angle sweeps.

    Its coefficients are those of the new bends, its chain lengths (and so its
    times) those of ``scene``; its positions no longer match its bends, so it is
    marked ``from_positions=False``.  The symbolic validity intervals use it to
    move one angle of a family whose chain lengths do not depend on the angle.

    Parameters
    ----------
    scene : CompiledScene
    bends : dict
        ``junction -> {chain (u, v): signed bend (rad)}``; junctions and chains not
        named keep their bends.

    Examples
    --------
    >>> import math
    >>> from granular_graph.topologies import y_split
    >>> s = with_bends(compile_scene(y_split(35.0)), {"split": {("split", "exit.upper"): math.radians(40),
    ...                                                          ("split", "exit.lower"): -math.radians(40)}})
    >>> s.from_positions, round(math.exp(s.records[1].log_coefficients[0]), 6)
    (False, 0.657224)
    """
    L = scene.__dict__.get("_layout") or validated_layout(scene.graph)
    c = _Compiler(scene.graph, L, override=bends)
    return replace(c.scene(), from_positions=False)


class _Compiler:
    """One compilation: bead kinds by small integer, memoised coefficients, canonical bends."""

    def __init__(self, G: nx.DiGraph, L: Layout, override: dict | None = None):
        self.G, self.L, self.override = G, L, override
        self.edges = tuple(L.n_beads)
        self.index = {e: i for i, e in enumerate(self.edges)}
        self.kinds: list = []  # distinct beads; memo keys use their numbers (a Bead hashes all its fields)
        self.by_id: dict = {}
        self.edge_kind = [self.bead_no(L.edge_bead[e]) for e in self.edges]
        self.memo: dict = {}
        self.canon: dict = {}  # bucket of 1e-11 rad -> the first bend magnitude seen there
        self.seen: dict = {}  # bend magnitude -> its canonical value

    def bead_no(self, bead) -> int:
        k = self.by_id.get(id(bead))
        if k is None:
            k = next((q for q, other in enumerate(self.kinds) if other == bead), None)
            if k is None:
                self.kinds.append(bead)
                k = len(self.kinds) - 1
            self.by_id[id(bead)] = k
        return k

    def scene(self) -> CompiledScene:
        L = self.L
        offsets = [log_wave_speed(b, 0.0) for b in self.kinds]
        widths = [math.log(pulse_width(b)) for b in self.kinds]
        role = {"source": self.source, "fan_out": self.fan_out, "merge": self.merge, "exit": self.exit}
        records = tuple(role[NODE_KINDS[L.kind[n]].role](n) for n in L.topo)
        scene = CompiledScene(
            graph=self.G,
            edges=self.edges,
            log_length=tuple(math.log(L.length(*e)) for e in self.edges),
            log_speed=tuple(offsets[k] for k in self.edge_kind),
            log_width=tuple(widths[k] for k in self.edge_kind),
            records=records,
        )
        scene.__dict__["_layout"] = L  # the validated layout, for with_bends (not part of the scene's value)
        return scene

    # -- bends -------------------------------------------------------------------------------------
    def canonical(self, x: float) -> float:
        # Bends that agree to round-off (mirror branches, the same angle at another lattice
        # node) get one value, so mirror paths stay bit-identical and the memo hits.
        m = x if x >= 0.0 else -x
        v = self.seen.get(m)
        if v is None:
            key = round(m * 1e11)
            for k in (key, key - 1, key + 1):
                v = self.canon.get(k)
                if v is not None and abs(v - m) <= _MIRROR_TOL:
                    break
            else:
                v = self.canon[key] = m
            self.seen[m] = v
        return v if x >= 0.0 else -v

    def bends_at(self, n) -> dict:
        """Signed bends (rad) at junction ``n``; see ``CompiledScene.bends``."""
        L = self.L
        angles = L.angles[n]
        if len(L.succ[n]) >= 2:  # a split's branches also get the turn's sense
            (x0, y0), (x1, y1) = L.pos[L.pred[n][0]], L.pos[n]
            rx, ry = x1 - x0, y1 - y0
            b = {}
            for s in L.succ[n]:
                xb, yb = L.pos[s]
                b[n, s] = angles[n, s] if rx * (yb - y1) - ry * (xb - x1) >= 0.0 else -angles[n, s]
        elif len(L.pred[n]) == 1:
            b = {(n, L.succ[n][0]): angles[n, L.succ[n][0]]}
        else:
            b = dict(angles)
        if self.override is not None and n in self.override:
            b = {e: self.override[n].get(e, v) for e, v in b.items()}
        return {e: self.canonical(v) for e, v in b.items()}

    # -- coefficients ------------------------------------------------------------------------------
    def beads_of(self, ks):
        # One bead kind: the mass ratios are 1 and the prefactors cancel, so leave them out.
        return None if all(k == ks[0] for k in ks) else [self.kinds[k] for k in ks]

    def corner_coefficient(self, bend, k_in, k_out) -> float:
        key = ("C", bend, k_in, k_out)
        if key not in self.memo:
            beads = self.beads_of((k_in, k_out))
            self.memo[key] = coef.log_corner_coefficient(bend) if beads is None else \
                coef.log_corner_coefficient(bend, incoming=beads[0], outgoing=beads[1])
        return self.memo[key]

    def split_coefficients(self, n, branch, k_in, k_outs, outs) -> tuple:
        key = ("S", tuple(branch), k_in, tuple(k_outs))
        if key not in self.memo:
            beads = self.beads_of((k_in,) + tuple(k_outs))
            try:
                self.memo[key] = tuple(coef.log_split_coefficients(branch) if beads is None else
                                       coef.log_split_coefficients(branch, incoming=beads[0], outgoing=beads[1:]))
            except UnsupportedJunctionError:
                try:  # again, to name the branches
                    coef.log_split_coefficients(branch, incoming=self.kinds[k_in],
                                                outgoing=[self.kinds[k] for k in k_outs],
                                                names=[f"branch {n!r} -> {self.edges[o][1]!r}" for o in outs])
                except UnsupportedJunctionError as exc:
                    raise UnsupportedJunctionError(f"split {n!r}: {exc}") from None
        return self.memo[key]

    # -- records -----------------------------------------------------------------------------------
    def source(self, n) -> Source:
        out = self.index[n, self.L.succ[n][0]]
        data = self.G.nodes[n]
        return Source(n, out, self.L.edge_bead[self.edges[out]], data.get("amplitude"),
                      data.get("striker_velocity"), float(data.get("time", 0.0)))

    def fan_out(self, n) -> FanOut:
        L = self.L
        i = self.index[L.pred[n][0], n]
        outs = tuple(self.index[n, s] for s in L.succ[n])
        b = self.bends_at(n)
        bends = tuple(b[self.edges[o]] for o in outs)
        k_in = self.edge_kind[i]
        if len(outs) == 1:
            lts = (self.corner_coefficient(abs(bends[0]), k_in, self.edge_kind[outs[0]]),)
        else:
            lts = self.split_coefficients(n, bends, k_in, [self.edge_kind[o] for o in outs], outs)
        return FanOut(n, L.kind[n], i, outs, bends, lts)

    def merge(self, n) -> Merge:
        L = self.L
        ins = tuple(self.index[p, n] for p in L.pred[n])
        o = self.index[n, L.succ[n][0]]
        b = self.bends_at(n)
        bends = tuple(b[self.edges[i]] for i in ins)
        k_out = self.edge_kind[o]
        fallback = tuple(self.corner_coefficient(abs(x), self.edge_kind[i], k_out) for i, x in zip(ins, bends))
        key = ("T", tuple(abs(x) for x in bends), tuple(self.edge_kind[i] for i in ins), k_out)
        if key not in self.memo:
            beads = self.beads_of(key[2] + (k_out,))
            self.memo[key] = Recombination(key[1], None if beads is None else beads[:-1],
                                           None if beads is None else beads[-1])
        return Merge(n, ins, o, bends, fallback, self.memo[key])

    def exit(self, n) -> Exit:
        return Exit(n, self.index[self.L.pred[n][0], n], self.L.pos[n], self.G.nodes[n].get("r"))
