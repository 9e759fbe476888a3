"""The graph schema of a scene, and its validation.

A scene is a :class:`networkx.DiGraph` (a DAG).  This module is the one place
where its attributes are defined.

Graph attributes
    ``bead`` : :class:`~granular_graph.materials.Bead`, optional
        Default bead of every chain and junction; the seed's steel bead if absent.
    ``name`` : str, optional.

Node attributes (a node is a **junction bead**)
    ``kind`` : one of ``source, split, corner, merge, exit``
        ``source``: in 0, out 1 (the bead the striker hits, or where a pulse is
        injected); ``split``: in 1, out >= 2; ``corner``: in 1, out 1 with a
        bend in (0, 90) degrees; ``merge``: in >= 2, out 1; ``exit``: in 1, out 0.
    ``pos`` : (x, y) in metres, finite.
    ``bead`` : Bead, optional (the junction bead; default the graph's bead).
    ``amplitude`` (N) or ``striker_velocity`` (m/s), sources only, optional:
        the excitation; ``time`` (s, default 0): when the pulse leaves the source.
    ``r`` : float, exits only, optional: normalised distance to the middle axis.

Edge attributes (an edge ``u -> v`` is a **chain**)
    ``n_beads`` : int >= 0, the beads strictly between the junction beads.
    ``bead`` : Bead, optional (default the graph's bead).

Geometry must close: ``|pos[v] - pos[u]| = R_u + n_beads D + R_v`` (that is
``(n_beads + 1) D`` for one bead kind).  Angles are never stored: bends follow
from the positions.  :func:`validate` checks all of this and raises a
:class:`~granular_graph.errors.GranularGraphError` subclass whose message names
the node or edge and says what would be valid.

Examples
--------
>>> import networkx as nx
>>> G = nx.DiGraph()
>>> G.add_node("s", kind="source", pos=(0.0, 0.0))
>>> G.add_node("e", kind="exit", pos=(11 * 0.0095, 0.0))
>>> G.add_edge("s", "e", n_beads=10)
>>> validate(G) is G
True
>>> G.edges["s", "e"]["n_beads"] = 9
>>> validate(G)
Traceback (most recent call last):
...
granular_graph.errors.GeometryError: chain 's' -> 'e' does not close: its junctions are 0.1045 m apart but 9 beads of D = 0.0095 m between junction beads span 0.095 m; set n_beads = 10 or move the nodes
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import networkx as nx
import numpy as np

from . import checks
from .errors import (
    BendAngleError,
    ChainLengthError,
    ClearanceError,
    CycleError,
    ExcitationError,
    GeometryError,
    GranularGraphError,
    NodeKindError,
    PositionError,
    SourceError,
    UnreachableExitError,
)
from .materials import DEFAULT_BEAD, Bead

__all__ = [
    "KINDS",
    "NODE_KINDS",
    "NodeKind",
    "kind_for",
    "EXCITATION_KEYS",
    "validate",
    "graph_bead",
    "node_bead",
    "edge_bead",
    "node_pos",
    "chain_length",
    "turn_angle",
    "junction_angles",
    "sources",
    "exits",
    "check_excitation",
    "Layout",
    "validated_layout",
    "check_overlaps",
    "describe_bead",
    "OVERLAP_RTOL",
    "POSITION_LIMIT",
    "MAX_CHAIN_BEADS",
    "LENGTH_RTOL_MAX",
    "STRIKER_VELOCITY_RANGE",
]

@dataclass(frozen=True)
class NodeKind:
    """One row of the kind table: a node kind, its degree rule and its role in the passes.

    Attributes
    ----------
    name : str
        The ``kind`` attribute value.
    n_in, n_out : tuple of (int, int or None)
        Allowed in- and out-degree, ``(low, high)``; ``high`` None is unbounded.
    role : str
        The compiled record the kind becomes (:mod:`granular_graph.compile`):
        ``"source"``, ``"fan_out"`` (one chain in, k >= 1 out: a corner is the
        one-branch fan-out), ``"merge"`` or ``"exit"``.
    bent : bool
        The kind must bend (a corner of no bend is one chain).
    """

    name: str
    n_in: tuple
    n_out: tuple
    role: str
    bent: bool = False

    def fits(self, n_in: int, n_out: int) -> bool:
        """Whether the degrees ``(n_in, n_out)`` are allowed for this kind."""
        return all(lo <= n and (hi is None or n <= hi) for n, (lo, hi) in ((n_in, self.n_in), (n_out, self.n_out)))

    @property
    def degrees(self) -> str:
        """The degree rule in words, e.g. ``'in 1 and out >= 2'``."""
        def rule(lo, hi):
            return f"{lo}" if hi == lo else f">= {lo}" if hi is None else f"{lo}..{hi}"
        return f"in {rule(*self.n_in)} and out {rule(*self.n_out)}"


NODE_KINDS = {k.name: k for k in (
    NodeKind("source", (0, 0), (1, 1), "source"),
    NodeKind("split", (1, 1), (2, None), "fan_out"),
    NodeKind("corner", (1, 1), (1, 1), "fan_out", bent=True),
    NodeKind("merge", (2, None), (1, 1), "merge"),
    NodeKind("exit", (1, 1), (0, 0), "exit"),
)}
"""The one table of node kinds: degree rules for :func:`validate` and ``orient``, roles for the compiler."""

KINDS = tuple(NODE_KINDS)
EXCITATION_KEYS = ("amplitude", "striker_velocity")

POSITION_LIMIT = 1e9
"""|x|, |y| of a junction bead in metres at most this: differences and lengths of positions stay
finite (``pos = 1e308`` would overflow them), and it is longer than the longest chain a memory holds
(MAX_CHAIN_BEADS beads of the largest 10 m bead)."""

MAX_CHAIN_BEADS = 10**7
"""``n_beads`` of one chain at most this: validate's overlap check holds about 100 bytes a bead
(1 GB here), and 10^7 beads of 9.5 mm make a 95 km chain."""

LENGTH_RTOL_MAX = 0.1
"""``validate(length_rtol=...)`` is in (0, LENGTH_RTOL_MAX]: above a tenth of a bead per bead the
closure check no longer tells n_beads from n_beads + 1 on a ten-bead chain."""

STRIKER_VELOCITY_RANGE = (1e-100, 1e100)
"""m/s.  A guard of the float range, not physics: the incident force grows as v^(6/5) times the
bead's stiffness and mass, and outside this range it would underflow to 0 (``log(0)``) or
overflow to inf for the beads of :mod:`granular_graph.materials`' ranges (1e-100 m/s gives at
least 1e-132 N, 1e100 m/s at most 1e136 N).  Amplitudes themselves are carried as logs and
need no bound."""


def kind_for(n_in: int, n_out: int) -> str | None:
    """The kind whose degree rule ``(n_in, n_out)`` fits, None if none does (corner before split: none overlap).

    Examples
    --------
    >>> kind_for(1, 3), kind_for(2, 1), kind_for(0, 2)
    ('split', 'merge', None)
    """
    return next((k.name for k in NODE_KINDS.values() if k.fits(n_in, n_out)), None)


def graph_bead(G: nx.DiGraph) -> Bead:
    """The scene's default bead (``G.graph['bead']``, else the seed's steel bead)."""
    return G.graph.get("bead", DEFAULT_BEAD)


def node_bead(G: nx.DiGraph, n) -> Bead:
    """The junction bead of node ``n``."""
    return G.nodes[n].get("bead", graph_bead(G))


def edge_bead(G: nx.DiGraph, u, v) -> Bead:
    """The bead of the chain ``u -> v``."""
    return G.edges[u, v].get("bead", graph_bead(G))


def node_pos(G: nx.DiGraph, n) -> tuple[float, float]:
    """Position of node ``n`` as a tuple of two floats (metres)."""
    x, y = G.nodes[n]["pos"]
    return float(x), float(y)


def chain_length(G: nx.DiGraph, u, v) -> float:
    """Distance between the centres of the junction beads of chain ``u -> v`` (m)."""
    (xu, yu), (xv, yv) = node_pos(G, u), node_pos(G, v)
    return math.hypot(xv - xu, yv - yu)


def turn_angle(G: nx.DiGraph, first: tuple, second: tuple) -> float:
    """Angle (radians, in [0, pi]) between the directions of two chains.

    Examples
    --------
    >>> import networkx as nx, math
    >>> G = nx.DiGraph()
    >>> G.add_nodes_from([("a", {"pos": (0, 0)}), ("b", {"pos": (1, 0)}), ("c", {"pos": (2, 1)})])
    >>> round(math.degrees(turn_angle(G, ("a", "b"), ("b", "c"))), 6)
    45.0
    """
    return Layout(G).turn(first, second)


def junction_angles(G: nx.DiGraph, n) -> dict[tuple, float]:
    """Bend of every chain at junction ``n``, in radians.

    For a split, each outgoing chain's angle to the incoming one; for a merge,
    each incoming chain's angle to the outgoing one; for a corner, its bend
    (keyed by both chains).  Sources and exits have no bends.
    """
    return Layout(G).junction_angles(n)


def sources(G: nx.DiGraph) -> list:
    """Nodes of kind ``source``, in insertion order."""
    return [n for n, k in G.nodes(data="kind") if k == "source"]


def exits(G: nx.DiGraph) -> list:
    """Nodes of kind ``exit``, in insertion order."""
    return [n for n, k in G.nodes(data="kind") if k == "exit"]


def check_excitation(where: str, *, amplitude=None, striker_velocity=None, time=None) -> None:
    """Raise :class:`ExcitationError` unless the given excitation values are valid.

    Examples
    --------
    >>> check_excitation("source 's'", amplitude=-1.0)
    Traceback (most recent call last):
    ...
    granular_graph.errors.ExcitationError: source 's': amplitude must be a finite number > 0 (N), got -1.0
    """
    if amplitude is not None and striker_velocity is not None:
        raise ExcitationError(f"{where}: give amplitude or striker_velocity, not both")
    if amplitude is not None:
        checks.positive(where, "amplitude", amplitude, unit="N", error=ExcitationError)
    if striker_velocity is not None:
        low, high = STRIKER_VELOCITY_RANGE
        checks.finite_number(where, "striker_velocity", striker_velocity, unit="m/s", low=low, high=high,
                             error=ExcitationError)
    if time is not None:
        checks.positive(where, "time", time, unit="s", allow_zero=True, error=ExcitationError)


def _check_pos(n, data) -> None:
    if "pos" not in data:
        raise PositionError(f"node {n!r} has no 'pos'; give pos=(x, y) in metres")
    pos = data["pos"]
    try:
        ok = len(pos) == 2
        for c in pos:
            checks.finite_number("", "pos", c, low=-POSITION_LIMIT, high=POSITION_LIMIT)
    except (TypeError, GranularGraphError):
        ok = False
    if not ok:
        raise PositionError(f"node {n!r} has pos={pos!r}; give two finite numbers (x, y) in metres, "
                            f"each {checks.describe_range(-POSITION_LIMIT, POSITION_LIMIT)}")


def _check_exit_r(n, data) -> None:
    r = data.get("r")
    if r is not None:
        checks.finite_number(f"exit {n!r}", "r", r, error=GranularGraphError)


def _check_n_beads(u, v, data) -> None:
    if "n_beads" not in data:
        raise ChainLengthError(f"chain {u!r} -> {v!r} has no 'n_beads'; give an integer >= 0")
    nb = data["n_beads"]
    if not checks.is_integer(nb):
        raise ChainLengthError(
            f"chain {u!r} -> {v!r} has n_beads={nb!r} ({type(nb).__name__}); give an integer >= 0"
        )
    if nb < 0:
        raise ChainLengthError(f"chain {u!r} -> {v!r} has n_beads={nb}; give an integer >= 0")
    if nb > MAX_CHAIN_BEADS:
        raise ChainLengthError(f"chain {u!r} -> {v!r} has n_beads={nb}; give an integer in [0, {MAX_CHAIN_BEADS:,}] "
                               "(one chain of at most ten million beads)")


class Layout:
    """Plain-dict snapshot of a scene's topology and geometry (no networkx views).

    Built once by :func:`layout`; validation and the analytic pass read it, so
    neither pays for networkx attribute views in its loops.  Positions must
    already be valid (``validate`` checks them first).
    """

    __slots__ = ("kind", "pos", "pred", "succ", "node_bead", "edge_bead", "n_beads", "order", "topo", "angles")

    def __init__(self, G: nx.DiGraph):
        default = G.graph.get("bead", DEFAULT_BEAD)
        nodes = G._node  # the node-attribute dicts, read once
        self.order = list(nodes)
        self.kind = {n: d.get("kind") for n, d in nodes.items()}
        self.pos = {n: (float(d["pos"][0]), float(d["pos"][1])) for n, d in nodes.items()}
        self.node_bead = {n: d.get("bead", default) for n, d in nodes.items()}
        self.pred = {n: list(p) for n, p in G._pred.items()}
        self.succ = {n: list(s) for n, s in G._succ.items()}
        self.edge_bead = {}
        self.n_beads = {}
        for u, nbrs in G._succ.items():
            for v, d in nbrs.items():
                self.edge_bead[u, v] = d.get("bead", default)
                self.n_beads[u, v] = d.get("n_beads")

    def vector(self, u, v) -> tuple[float, float]:
        (xu, yu), (xv, yv) = self.pos[u], self.pos[v]
        return xv - xu, yv - yu

    def length(self, u, v) -> float:
        return math.hypot(*self.vector(u, v))

    def turn(self, first: tuple, second: tuple) -> float:
        ax, ay = self.vector(*first)
        bx, by = self.vector(*second)
        return abs(math.atan2(ax * by - ay * bx, ax * bx + ay * by))

    def chain_beads(self, u, v) -> list[tuple[float, float]]:
        """Centres of the ``n_beads`` beads of chain ``u -> v``, from ``u`` on.

        The k-th bead (from 0) sits ``R_u + (k + 1/2) D`` from ``u``'s centre,
        so neighbours touch and the chain closes on ``v``.
        """
        d = self.edge_bead[u, v].diameter
        dx, dy = self.vector(u, v)
        length = math.hypot(dx, dy)
        x0, y0 = self.pos[u]
        ru = self.node_bead[u].radius
        out = []
        for k in range(self.n_beads[u, v]):
            s = (ru + (k + 0.5) * d) / length
            out.append((x0 + s * dx, y0 + s * dy))
        return out

    def junction_angles(self, n) -> dict[tuple, float]:
        return junction_turns(n, self.pred[n], self.succ[n], self.turn)


def closure_error(u, v, dist: float, n_beads: int, diameter: float, ru: float, rv: float) -> GeometryError:
    """The error of chain ``u -> v`` whose junctions are ``dist`` apart (one message for every checker)."""
    expected = ru + rv + n_beads * diameter
    fit = (dist - ru - rv) / diameter
    hint = f"set n_beads = {round(fit)} or move the nodes" if fit > -0.5 else "move the nodes apart"
    return GeometryError(
        f"chain {u!r} -> {v!r} does not close: its junctions are {dist:.6g} m apart but "
        f"{n_beads} beads of D = {diameter:.6g} m between junction beads span {expected:.6g} m; {hint}"
    )


def straight_corner_error(n, a, c) -> BendAngleError:
    """The error of corner ``n`` between ``a -> n`` and ``n -> c`` that does not bend."""
    return BendAngleError(
        f"corner {n!r} has a bend of 0 degrees between {a!r} -> {n!r} and {n!r} -> {c!r}; "
        "a corner needs a bend in (0, 90) degrees: move the node, or make the two chains one"
    )


def bend_error(kind: str, n, edge: tuple, angle: float) -> BendAngleError:
    """The error of a chain ``edge`` bending by ``angle`` (rad) >= 90 degrees at junction ``n``."""
    what = "branch" if kind == "split" else "chain"
    return BendAngleError(
        f"{kind} {n!r}: {what} {edge[0]!r} -> {edge[1]!r} bends by {math.degrees(angle):.6g} "
        "degrees; bends must be below 90 degrees (no forward momentum is transmitted at 90)"
    )


def clearance_error(n, ea: tuple, eb: tuple, theta_deg: float) -> ClearanceError:
    """The error of chains ``ea`` and ``eb`` whose first beads at junction ``n`` overlap."""
    return ClearanceError(
        f"at junction {n!r} the first beads of chains {ea[0]!r} -> {ea[1]!r} and "
        f"{eb[0]!r} -> {eb[1]!r} overlap: their axes are {theta_deg:.6g} degrees apart; "
        "equal beads need at least 60 degrees (a symmetric split or merge at least "
        "30 degrees per branch, the seed's clearance limit)"
    )


ANGLE_EPS = 1e-9
"""rad: a bend below this is "no bend", one within it of 90 degrees is "90 degrees"."""
CLEARANCE_RTOL = 1e-9
"""First beads at a junction closer than ``(R_a + R_b)(1 - CLEARANCE_RTOL)`` overlap."""


def junction_turns(n, pred, succ, turn) -> dict:
    """The bend of every chain at junction ``n`` (predecessors ``pred``, successors ``succ``), with
    ``turn(first chain, second chain)`` the angle between two chains (a float, or rows of designs).

    A fan-out's branches are measured from the incoming chain (a corner's incoming chain gets
    its one bend too), a merge's incoming chains against the outgoing one; sources and exits
    have none.
    """
    ins = [(p, n) for p in pred]
    outs = [(n, s) for s in succ]
    if len(ins) == 1 and outs:
        angles = {e: turn(ins[0], e) for e in outs}
        if len(outs) == 1:
            angles[ins[0]] = angles[outs[0]]
        return angles
    if len(outs) == 1 and ins:
        return {e: turn(e, outs[0]) for e in ins}
    return {}


def _check_closure(L: Layout, u, v, rtol: float) -> None:
    bead = L.edge_bead[u, v]
    nb = L.n_beads[u, v]
    ru, rv = L.node_bead[u].radius, L.node_bead[v].radius
    expected = ru + rv + nb * bead.diameter
    dist = L.length(u, v)
    if abs(dist - expected) > rtol * expected:
        raise closure_error(u, v, dist, nb, bead.diameter, ru, rv)


def _check_bends(L: Layout, n, kind, angles: dict) -> None:
    for edge, angle in angles.items():
        if NODE_KINDS[kind].bent and angle < ANGLE_EPS:
            raise straight_corner_error(n, L.pred[n][0], L.succ[n][0])
        if angle >= math.pi / 2 - ANGLE_EPS:
            raise bend_error(kind, n, edge, angle)


_DENSE_DEGREE = 32
"""Junctions of more chains than this search their first beads' clashes with a k-d tree, not all pairs."""


def _first_clearance_clash(L: Layout):
    """``(position in L.order, ClearanceError)`` of the first junction whose chains' first beads overlap
    (its first such pair of chains, in the order pred then succ), or None; all junctions at once.

    The chains at a junction are taken in the order ``pred`` then ``succ``; bead ``i`` next to ``n`` on a
    chain sits ``R_n + r`` from ``n``'s centre towards the far node (``r``: the chain's bead, or the far
    junction bead of an empty chain).  Pairs are checked per junction: all of them where a junction has
    few chains, a k-d tree of its first beads where it has many, so no step is quadratic in the scene.
    """
    at = {n: q for q, n in enumerate(L.order)}
    ends = [(q, e, other) for q, n in enumerate(L.order)
            for e, other in [((p, n), p) for p in L.pred[n]] + [((n, s), s) for s in L.succ[n]]]
    if not ends:
        return None
    q = np.array([t[0] for t in ends], dtype=np.int64)
    o = np.array([at[t[2]] for t in ends], dtype=np.int64)
    node_xy = np.array([L.pos[n] for n in L.order], dtype=float).reshape(-1, 2)
    node_r = np.array([L.node_bead[n].radius for n in L.order])
    r = np.array([L.edge_bead[e].radius if L.n_beads[e] > 0 else L.node_bead[other].radius
                  for _, e, other in ends])
    d = node_xy[o] - node_xy[q]
    first = node_xy[q] + d * ((node_r[q] + r) / np.hypot(d[:, 0], d[:, 1]))[:, None]
    degree = np.bincount(q, minlength=len(L.order))
    start = np.cumsum(degree) - degree
    pairs = []
    for k in np.unique(degree[degree >= 2]).tolist():
        nodes = np.nonzero(degree == k)[0]
        if k <= _DENSE_DEGREE:
            i, j = np.triu_indices(k, 1)
            pairs.append(np.stack([(start[nodes, None] + i).ravel(), (start[nodes, None] + j).ravel()], axis=1))
        else:
            from scipy.spatial import cKDTree

            for m in nodes.tolist():
                sl = slice(start[m], start[m] + k)
                near = cKDTree(first[sl]).query_pairs(2.0 * r[sl].max(), output_type="ndarray")
                pairs.append(start[m] + near.astype(np.int64).reshape(-1, 2))
    if not pairs:
        return None
    pairs = np.concatenate(pairs)
    a, b = pairs[:, 0], pairs[:, 1]
    gap = first[b] - first[a]
    bad = np.nonzero(np.hypot(gap[:, 0], gap[:, 1]) < (r[a] + r[b]) * (1.0 - CLEARANCE_RTOL))[0]
    if not len(bad):
        return None
    c = bad[np.lexsort((b[bad], a[bad]))[0]]  # the first pair in order: a junction's, then its chains'
    (qa, ea, oa), (_, eb, ob) = ends[a[c]], ends[b[c]]
    n = L.order[qa]
    return qa, clearance_error(n, ea, eb, math.degrees(L.turn((n, oa), (n, ob))))


def validate(G: nx.DiGraph, *, length_rtol: float = 1e-6) -> nx.DiGraph:
    """Check that ``G`` is a valid scene; return it unchanged.

    Parameters
    ----------
    G : networkx.DiGraph
        The scene (schema in the module docstring).
    length_rtol : float
        Relative tolerance on chain closure (junction distance vs bead length), a finite
        number in (0, 0.1] (:data:`LENGTH_RTOL_MAX`).

    Returns
    -------
    networkx.DiGraph
        ``G`` itself, so builders can ``return validate(G)``.

    Raises
    ------
    GranularGraphError
        A subclass naming the node or edge at fault: CycleError, NodeKindError,
        PositionError, ChainLengthError, SourceError, ExcitationError,
        UnreachableExitError, GeometryError, BendAngleError, ClearanceError.
    """
    validated_layout(G, length_rtol=length_rtol)
    return G


def _topological_order(L: Layout) -> list | None:
    """Kahn's algorithm on the snapshot; None if there is a cycle."""
    missing = {n: len(p) for n, p in L.pred.items()}
    ready = [n for n in L.order if missing[n] == 0]
    order = []
    while ready:
        n = ready.pop()
        order.append(n)
        for s in L.succ[n]:
            missing[s] -= 1
            if missing[s] == 0:
                ready.append(s)
    return order if len(order) == len(L.order) else None


OVERLAP_RTOL = 1e-9
"""Beads closer than ``(R_i + R_j)(1 - OVERLAP_RTOL)`` overlap: a scene starts with none (validate and the DEM)."""


def describe_bead(label) -> str:
    """A bead's name in messages, from its label ``("node", n)``, ``("chain", (u, v), k)`` or another part's.

    Examples
    --------
    >>> describe_bead(("chain", ("a", "b"), 2)), describe_bead(("node", "s"))
    ("bead 3 of chain 'a' -> 'b'", "junction bead 's'")
    """
    if label[0] == "node":
        return f"junction bead {label[1]!r}"
    if label[0] == "chain":
        (u, v), k = label[1], label[2]
        return f"bead {k + 1} of chain {u!r} -> {v!r}"
    return f"{label[0]} bead {label[2] + 1 if len(label) > 2 else ''} of {label[1]!r}".replace("  ", " ")


def check_overlaps(pos, radius, labels, pairs=None) -> None:
    """Raise :class:`GeometryError` naming the first two beads that overlap.

    Parameters
    ----------
    pos : ndarray, shape (n, 2)
        Bead centres (m).
    radius : ndarray, shape (n,)
    labels : sequence
        Per bead, a label for :func:`describe_bead`.
    pairs : ndarray of shape (m, 2), optional
        The candidate pairs; default every pair closer than twice the largest radius.
    """
    pos, radius = np.asarray(pos, dtype=float), np.asarray(radius, dtype=float)
    if pairs is None:
        from scipy.spatial import cKDTree

        pairs = cKDTree(pos).query_pairs(2.0 * radius.max(), output_type="ndarray")
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    if not len(pairs):
        return
    i, j = pairs[:, 0], pairs[:, 1]
    reach = radius[i] + radius[j]
    dist = np.linalg.norm(pos[j] - pos[i], axis=1)
    # Far from the origin a centre carries the round-off of its coordinates: allow a few ulps of them
    # (a chain of millions of beads reaches 1e4 m, where 1e-9 of a bead is below one ulp).
    scale = np.maximum(np.abs(pos[i]).max(axis=1), np.abs(pos[j]).max(axis=1))
    bad = np.nonzero(dist < reach * (1.0 - OVERLAP_RTOL) - 16.0 * np.finfo(float).eps * scale)[0]
    if len(bad):
        c = bad[np.lexsort((j[bad], i[bad]))[0]]  # the first pair in bead order: the same message every run
        raise GeometryError(
            f"{describe_bead(labels[i[c]])} and {describe_bead(labels[j[c]])} overlap by "
            f"{reach[c] - dist[c]:.3g} m at the start; move the chains apart (beads must start with zero overlap)"
        )


def _check_no_overlaps(L: Layout) -> None:
    """Every bead of the scene -- junction beads and chain beads -- against every other."""
    edges = list(L.n_beads)
    at = {n: q for q, n in enumerate(L.order)}
    node_pos = np.array([L.pos[n] for n in L.order], dtype=float).reshape(-1, 2)
    node_r = np.array([L.node_bead[n].radius for n in L.order])
    ui = np.array([at[u] for u, _ in edges], dtype=np.int64)
    vi = np.array([at[v] for _, v in edges], dtype=np.int64)
    count = np.array([L.n_beads[e] for e in edges], dtype=np.int64)
    d = np.array([L.edge_bead[e].diameter for e in edges])
    start, vec = node_pos[ui], node_pos[vi] - node_pos[ui]
    # bead k of chain u -> v sits R_u + (k + 1/2) D from u's centre (Layout.chain_beads)
    edge = np.repeat(np.arange(len(edges)), count)
    k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    frac = (node_r[ui][edge] + (k + 0.5) * d[edge]) / np.hypot(vec[edge, 0], vec[edge, 1])
    chain_pos = start[edge] + frac[:, None] * vec[edge]
    pos = np.concatenate([node_pos, chain_pos])
    radius = np.concatenate([node_r, 0.5 * d[edge]])
    check_overlaps(pos, radius, _SceneLabels(L.order, edges, edge, k))


class _SceneLabels:
    """Bead labels of :func:`_check_no_overlaps`, made only for the message: junction beads, then chain beads."""

    def __init__(self, order, edges, edge, k):
        self.order, self.edges, self.edge, self.k = order, edges, edge, k

    def __getitem__(self, q):
        n = len(self.order)
        return ("node", self.order[q]) if q < n else ("chain", self.edges[self.edge[q - n]], int(self.k[q - n]))


def validated_layout(G: nx.DiGraph, *, length_rtol: float = 1e-6) -> Layout:
    """Validate ``G`` (see :func:`validate`) and return its :class:`Layout`.

    The layout also carries ``topo`` (a topological order of the nodes) and
    ``angles`` (:meth:`Layout.junction_angles` of every node), so callers such
    as the analytic pass need not recompute them.
    """
    checks.finite_number("validate", "length_rtol", length_rtol, low=0.0, high=LENGTH_RTOL_MAX,
                         inclusive=(False, True))
    if not isinstance(G, nx.DiGraph) or G.is_multigraph():
        raise GranularGraphError(
            f"a scene is a networkx.DiGraph, got {type(G).__name__}; build it with nx.DiGraph()"
        )
    if G.number_of_nodes() == 0:
        raise GranularGraphError("the scene has no nodes; it needs at least a source and an exit")
    bead = G.graph.get("bead", DEFAULT_BEAD)
    if not isinstance(bead, Bead):
        raise GranularGraphError(f"graph attribute 'bead' must be a Bead, got {bead!r}")
    for n, data in G.nodes(data=True):
        checks.node_id("node id", n)
        kind = data.get("kind")
        if kind not in KINDS:
            raise NodeKindError(f"node {n!r} has kind={kind!r}; valid kinds: {', '.join(KINDS)}")
        _check_pos(n, data)
        if "bead" in data and not isinstance(data["bead"], Bead):
            raise GranularGraphError(f"node {n!r}: 'bead' must be a Bead, got {data['bead']!r}")
        if kind == "exit":
            _check_exit_r(n, data)
        if kind != "source" and any(k in data for k in EXCITATION_KEYS + ("time",)):
            raise ExcitationError(
                f"node {n!r} is a {kind} but carries an excitation; only sources take "
                "amplitude, striker_velocity or time"
            )
    if any(not isinstance(n, str) for n in G):  # ids print as strings: 1 and "1" would be one name
        printed: dict = {}
        for n in G:
            other = printed.setdefault(str(n), n)
            if other is not n and other != n:
                raise GranularGraphError(f"nodes {other!r} and {n!r} print as one id {str(n)!r} in every output; "
                                         "rename one of them")
    L = Layout(G)
    topo = _topological_order(L)
    if topo is None:
        cycle = nx.find_cycle(G)
        path = " -> ".join(repr(u) for u, _ in cycle) + f" -> {cycle[0][0]!r}"
        raise CycleError(f"the network has a cycle {path}; chains must form a DAG")
    for (u, v), data in zip(L.n_beads, (d for _, _, d in G.edges(data=True))):
        _check_n_beads(u, v, data)
        if "bead" in data and not isinstance(data["bead"], Bead):
            raise GranularGraphError(f"chain {u!r} -> {v!r}: 'bead' must be a Bead, got {data['bead']!r}")
    srcs = [n for n in L.order if L.kind[n] == "source"]
    if not srcs:
        raise SourceError("the network has no node of kind 'source'; add one where the pulse enters")
    for s in srcs:
        n_out = len(L.succ[s])
        if n_out == 0:
            raise SourceError(f"source {s!r} has no outgoing chain; connect it to the network")
        if n_out > 1:
            raise SourceError(
                f"source {s!r} has {n_out} outgoing chains; a source feeds exactly one "
                "chain (put a split after it)"
            )
        data = G.nodes[s]
        if "time" in data and data["time"] is None:  # amplitude=None is "not set"; a present time is read as a number
            raise ExcitationError(f"source {s!r}: time is None; give a number of seconds >= 0 or leave the key out")
        check_excitation(
            f"source {s!r}",
            amplitude=data.get("amplitude"),
            striker_velocity=data.get("striker_velocity"),
            time=data.get("time"),
        )
    reached = set(srcs)
    stack = list(srcs)
    while stack:
        for s in L.succ[stack.pop()]:
            if s not in reached:
                reached.add(s)
                stack.append(s)
    for e in L.order:
        if L.kind[e] == "exit" and e not in reached:
            roots = sorted((repr(a) for a in nx.ancestors(G, e) if not L.pred[a]), key=str)
            via = f" (its upstream starts at {', '.join(roots)}, not a source)" if roots else ""
            raise UnreachableExitError(
                f"exit {e!r} is unreachable from every source{via}; connect it downstream of a source"
            )
    for n in L.order:
        kind, n_in, n_out = L.kind[n], len(L.pred[n]), len(L.succ[n])
        if not NODE_KINDS[kind].fits(n_in, n_out):
            raise NodeKindError(
                f"node {n!r} is a {kind} with in-degree {n_in} and out-degree {n_out}; "
                f"a {kind} needs {NODE_KINDS[kind].degrees} "
                f"(this degree fits: {kind_for(n_in, n_out) or 'none (no kind has this degree)'})"
            )
    for e in L.n_beads:
        _check_closure(L, *e, length_rtol)
    angles = {}
    clash = _first_clearance_clash(L)  # raised in node order, after the bends of the nodes before it
    for q, n in enumerate(L.order):
        angles[n] = L.junction_angles(n)
        _check_bends(L, n, L.kind[n], angles[n])
        if clash is not None and clash[0] == q:
            raise clash[1]
    _check_no_overlaps(L)
    L.topo = topo
    L.angles = angles
    return L
