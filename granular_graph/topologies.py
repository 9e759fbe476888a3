"""Builders of validated scenes, and scene specifications / files.

Contract
--------
Every builder returns a graph that passed :func:`~granular_graph.network.validate`,
with junction positions (metres) that close exactly:
``|pos[v] - pos[u]| = (n_beads + 1) D``.  Angles are keyword ``alpha_deg`` in
degrees (the only place degrees appear); the graph stores positions only.
Exits carry ``r``, the seed's normalised distance to the middle axis, where a
builder defines one.

:func:`from_spec` builds a scene from a dict shaped like a scene file and
:func:`load_scene` reads one from TOML; both name the offending key on error.

Examples
--------
>>> G = paper_network(2, alpha_deg=35)
>>> sorted(G.nodes[e]["r"] for e in G if G.nodes[e]["kind"] == "exit")
[-0.5, 0.0, 0.5]
>>> G = from_spec({"network": {"builder": "y_split", "alpha_deg": 40.0}})
>>> G.number_of_edges()
3
"""

from __future__ import annotations

import inspect
import math
import numbers
import tomllib
from pathlib import Path
from typing import Any, Callable

import networkx as nx

from .errors import GranularGraphError, SceneError
from .materials import DEFAULT_BEAD, Bead, Material, get_material
from .network import check_excitation, sources, validate

__all__ = [
    "chain",
    "corner",
    "y_split",
    "y_merge",
    "paper_network",
    "honeycomb",
    "focusing",
    "orient",
    "assign_beads",
    "BUILDERS",
    "from_spec",
    "load_scene",
]


def _count(name: str, value, minimum: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise GranularGraphError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _angle(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not (0.0 < value < 90.0):
        raise GranularGraphError(f"{name} must be a number of degrees in (0, 90), got {value!r}")
    return math.radians(float(value))


def _bead(bead) -> Bead:
    if bead is None:
        return DEFAULT_BEAD
    if not isinstance(bead, Bead):
        raise GranularGraphError(f"bead must be a Bead, got {bead!r}")
    return bead


def _new(bead: Bead, name: str) -> nx.DiGraph:
    return nx.DiGraph(bead=bead, name=name)


def _step(pos, n_beads: int, d: float, angle: float) -> tuple[float, float]:
    length = (n_beads + 1) * d
    return pos[0] + length * math.cos(angle), pos[1] + length * math.sin(angle)


def chain(n_beads: int = 20, *, bead: Bead | None = None) -> nx.DiGraph:
    """A straight chain: a source, ``n_beads`` beads, an exit.

    Examples
    --------
    >>> G = chain(10)
    >>> G.nodes["exit"]["pos"]
    (0.1045, 0.0)
    """
    n = _count("n_beads", n_beads)
    b = _bead(bead)
    G = _new(b, f"chain({n})")
    G.add_node("source", kind="source", pos=(0.0, 0.0))
    G.add_node("exit", kind="exit", pos=_step((0.0, 0.0), n, b.diameter, 0.0), r=0.0)
    G.add_edge("source", "exit", n_beads=n)
    return validate(G)


def corner(
    alpha_deg: float = 35.0, entry_beads: int = 10, exit_beads: int = 10, *, bead: Bead | None = None
) -> nx.DiGraph:
    """A chain with one bend of ``alpha_deg``: source -> corner -> exit.

    Examples
    --------
    >>> G = corner(30.0)
    >>> [G.nodes[n]["kind"] for n in G]
    ['source', 'corner', 'exit']
    """
    a = _angle("alpha_deg", alpha_deg)
    ne, nx_ = _count("entry_beads", entry_beads), _count("exit_beads", exit_beads)
    b = _bead(bead)
    G = _new(b, f"corner({alpha_deg})")
    c = _step((0.0, 0.0), ne, b.diameter, 0.0)
    G.add_node("source", kind="source", pos=(0.0, 0.0))
    G.add_node("corner", kind="corner", pos=c)
    G.add_node("exit", kind="exit", pos=_step(c, nx_, b.diameter, a))
    G.add_edge("source", "corner", n_beads=ne)
    G.add_edge("corner", "exit", n_beads=nx_)
    return validate(G)


def y_split(
    alpha_deg: float = 35.0, entry_beads: int = 10, branch_beads: int = 10, *, bead: Bead | None = None
) -> nx.DiGraph:
    """A symmetric Y: source -> split -> two exits at +-alpha (r = +-1/2).

    Examples
    --------
    >>> G = y_split(45.0)
    >>> sorted(G.successors("split"))
    ['exit.lower', 'exit.upper']
    """
    a = _angle("alpha_deg", alpha_deg)
    ne, nb = _count("entry_beads", entry_beads), _count("branch_beads", branch_beads)
    b = _bead(bead)
    G = _new(b, f"y_split({alpha_deg})")
    s = _step((0.0, 0.0), ne, b.diameter, 0.0)
    G.add_node("source", kind="source", pos=(0.0, 0.0))
    G.add_node("split", kind="split", pos=s)
    G.add_edge("source", "split", n_beads=ne)
    for name, sign in (("upper", 1.0), ("lower", -1.0)):
        G.add_node(f"exit.{name}", kind="exit", pos=_step(s, nb, b.diameter, sign * a), r=sign * 0.5)
        G.add_edge("split", f"exit.{name}", n_beads=nb)
    return validate(G)


def y_merge(
    alpha_deg: float = 35.0, branch_beads: int = 10, exit_beads: int = 10, *, bead: Bead | None = None
) -> nx.DiGraph:
    """Two synchronised sources whose chains merge at +-alpha into one exit chain.

    Examples
    --------
    >>> G = y_merge(35.0)
    >>> sorted(G.predecessors("merge"))
    ['source.lower', 'source.upper']
    """
    a = _angle("alpha_deg", alpha_deg)
    nb, nx_ = _count("branch_beads", branch_beads), _count("exit_beads", exit_beads)
    b = _bead(bead)
    G = _new(b, f"y_merge({alpha_deg})")
    m = (0.0, 0.0)
    G.add_node("merge", kind="merge", pos=m)
    for name, sign in (("upper", 1.0), ("lower", -1.0)):
        # The source sits back along the branch, so the branch arrives at the merge at -+alpha.
        src = _step(m, nb, b.diameter, math.pi - sign * a)
        G.add_node(f"source.{name}", kind="source", pos=src, time=0.0)
        G.add_edge(f"source.{name}", "merge", n_beads=nb)
    G.add_node("exit", kind="exit", pos=_step(m, nx_, b.diameter, 0.0), r=0.0)
    G.add_edge("merge", "exit", n_beads=nx_)
    return validate(G)


def paper_network(
    levels: int,
    alpha_deg: float = 35.0,
    branch_beads: int = 6,
    entry_beads: int = 10,
    exit_beads: int = 5,
    *,
    link_beads: int | None = None,
    bead: Bead | None = None,
) -> nx.DiGraph:
    """The seed's ordered network of level N (its Fig. 1).

    An entry chain of ``entry_beads`` leads to the first split; every split
    sends two branches of ``branch_beads`` at +-alpha to the lattice nodes of
    the next level; each lattice node is a corner (on the sides) or a merge
    (inside), followed by a straight link of ``link_beads`` (default
    ``branch_beads``) to the next split.  After level N the N+1 lattice nodes
    lead through exit chains of ``exit_beads`` to the exits, at
    r = 1/2 - j/N for j = 0..N (r = 1/2 at the top, y > 0).

    Node ids: ``source``, ``split.K.J`` (K = 0..N-1), ``node.K.J`` (K = 1..N,
    J = 0..K from the top), ``exit.J``.

    Examples
    --------
    >>> G = paper_network(4)
    >>> from collections import Counter
    >>> sorted(Counter(k for _, k in G.nodes(data="kind")).items())
    [('corner', 8), ('exit', 5), ('merge', 6), ('source', 1), ('split', 10)]
    """
    n = _count("levels", levels, 1)
    a = _angle("alpha_deg", alpha_deg)
    nb, ne, nx_ = _count("branch_beads", branch_beads), _count("entry_beads", entry_beads), _count(
        "exit_beads", exit_beads
    )
    nl = nb if link_beads is None else _count("link_beads", link_beads)
    b = _bead(bead)
    d = b.diameter
    G = _new(b, f"paper_network({n}, alpha_deg={alpha_deg}, branch_beads={nb})")
    G.add_node("source", kind="source", pos=(0.0, 0.0))
    x_split = (ne + 1) * d
    G.add_node("split.0.0", kind="split", pos=(x_split, 0.0))
    G.add_edge("source", "split.0.0", n_beads=ne)
    dx, dy = (nb + 1) * d * math.cos(a), (nb + 1) * d * math.sin(a)
    for k in range(1, n + 1):
        x_node = x_split + dx
        for j in range(k + 1):
            node = f"node.{k}.{j}"
            kind = "corner" if j in (0, k) else "merge"
            G.add_node(node, kind=kind, pos=(x_node, (k - 2 * j) * dy))
            for jp in (j - 1, j):  # the splits of the previous level that feed this node
                if 0 <= jp <= k - 1:
                    G.add_edge(f"split.{k - 1}.{jp}", node, n_beads=nb)
            if k < n:
                G.add_node(f"split.{k}.{j}", kind="split", pos=(x_node + (nl + 1) * d, (k - 2 * j) * dy))
                G.add_edge(node, f"split.{k}.{j}", n_beads=nl)
            else:
                G.add_node(
                    f"exit.{j}", kind="exit", pos=(x_node + (nx_ + 1) * d, (k - 2 * j) * dy), r=0.5 - j / n
                )
                G.add_edge(node, f"exit.{j}", n_beads=nx_)
        x_split = x_node + (nl + 1) * d
    return validate(G)


def orient(U: nx.Graph, sources, *, bead: Bead | None = None, name: str | None = None) -> nx.DiGraph:
    """The DAG of first arrivals of an embedded undirected layout.

    A leading pulse leaves every source along its one chain and, at every
    junction, can go on into any chain that bends by less than 90 degrees from
    the one it came by (a sharper turn transmits no forward momentum).  Each
    chain is directed the way the first pulse through it travels (Dijkstra over
    (node, incoming chain) states, with travel times L / V at one amplitude for
    every chain's beads, so mixed beads order correctly); chains no leading
    pulse can enter are left out, and so are nodes left without a chain.  Kinds
    follow from the directed degrees: in 0 a source, out 0 an exit, in 1 a
    split or corner, in >= 2 and out 1 a merge.

    Parameters
    ----------
    U : networkx.Graph
        Nodes with ``pos`` (m) and optionally ``bead``, ``r``, and source
        excitations; edges with ``n_beads`` and optionally ``bead``; graph
        ``bead``/``name`` optional.
    sources : iterable
        The nodes where pulses enter; each must have exactly one chain.
    bead : Bead, optional
        Default bead (else ``U.graph['bead']``, else the seed's).

    Raises
    ------
    GranularGraphError
        A source that is not a node or has other than one chain; a node where
        pulses would arrive by two chains and leave by two (not a junction kind),
        or arrive by two and not leave; and any error of :func:`validate`.

    Examples
    --------
    >>> U = nx.Graph()
    >>> U.add_node("a", pos=(0.0, 0.0)); U.add_node("b", pos=(0.057, 0.0))
    >>> U.add_edge("a", "b", n_beads=5)
    >>> G = orient(U, ["b"])
    >>> list(G.edges), G.nodes["a"]["kind"]
    ([('b', 'a')], 'exit')
    """
    import heapq

    from .solitary import wave_speed

    if not isinstance(U, nx.Graph) or U.is_directed() or U.is_multigraph():
        raise GranularGraphError(f"orient needs an undirected networkx.Graph, got {type(U).__name__}")
    default = bead if bead is not None else U.graph.get("bead", DEFAULT_BEAD)
    srcs = list(sources)
    for s in srcs:
        if s not in U:
            raise GranularGraphError(f"source {s!r} is not a node of the layout")
        if U.degree(s) != 1:
            raise GranularGraphError(f"source {s!r} has {U.degree(s)} chains; a source feeds exactly one chain")
    for n, data in U.nodes(data=True):
        if "pos" not in data:
            raise GranularGraphError(f"node {n!r} has no 'pos'; give pos=(x, y) in metres")
    pos = {n: (float(d["pos"][0]), float(d["pos"][1])) for n, d in U.nodes(data=True)}

    def unit(u, v):
        dx, dy = pos[v][0] - pos[u][0], pos[v][1] - pos[u][1]
        length = math.hypot(dx, dy)
        return dx / length, dy / length, length

    cost = {}
    for u, v, d in U.edges(data=True):
        b = d.get("bead", default)
        cost[u, v] = cost[v, u] = unit(u, v)[2] / wave_speed(b, 1.0)
    # States are directed chains (u, v): a pulse travelling from u to v, reaching v at time t.
    best: dict = {}
    heap = [(cost[s, next(iter(U[s]))], s, next(iter(U[s]))) for s in srcs]
    heapq.heapify(heap)
    cos_limit = 1e-9  # a turn must keep a positive forward component: bend < 90 degrees
    while heap:
        t, u, v = heapq.heappop(heap)
        if (u, v) in best or (v, u) in best:
            continue  # this chain is already carrying a first pulse (in either direction)
        best[u, v] = t
        ax, ay, _ = unit(u, v)
        for w in U[v]:
            if w == u or (v, w) in best or (w, v) in best:
                continue
            bx, by, _ = unit(v, w)
            if ax * bx + ay * by > cos_limit:
                heapq.heappush(heap, (t + cost[v, w], v, w))
    G = nx.DiGraph(bead=default, name=name or U.graph.get("name", "oriented layout"))
    used = {n for e in best for n in e}
    for n in U.nodes:
        if n in used:
            G.add_node(n, **{k: v for k, v in U.nodes[n].items() if k != "kind"})
    for (u, v) in best:
        G.add_edge(u, v, **U.edges[u, v])
    for n in G.nodes:
        n_in, n_out = G.in_degree(n), G.out_degree(n)
        if n_in == 0:
            kind = "source"
        elif n_out == 0:
            if n_in > 1:
                raise GranularGraphError(
                    f"node {n!r}: first pulses arrive by {n_in} chains and none leaves; add an exit chain"
                )
            kind = "exit"
        elif n_in == 1:
            kind = "split" if n_out > 1 else "corner"
        elif n_out == 1:
            kind = "merge"
        else:
            raise GranularGraphError(
                f"node {n!r}: first pulses arrive by {n_in} chains and leave by {n_out}; a junction is a "
                "split or a merge (separate it into a merge followed by a split)"
            )
        G.nodes[n]["kind"] = kind
        if kind != "exit":
            G.nodes[n].pop("r", None)
    return validate(G)


def honeycomb(
    rows: int = 3,
    cols: int = 4,
    alpha_deg: float = 35.0,
    branch_beads: int = 6,
    *,
    link_beads: int | None = None,
    lead_beads: int = 10,
    side: str = "left",
    excite: str = "middle",
    bead: Bead | None = None,
) -> nx.DiGraph:
    """A band of the seed's hexagonal lattice that can be excited from either side.

    ``cols`` columns of splits and merges (``rows`` junctions in even columns,
    ``rows - 1`` in odd ones, so the band is symmetric about its axis), joined
    by diagonal chains of ``branch_beads`` at +-alpha and straight links of
    ``link_beads`` (default ``branch_beads``); every junction of the first and
    last columns has a lead chain of ``lead_beads`` to a terminal, ``L.i`` on
    the left and ``R.i`` on the right.  With an even ``cols`` the layout is
    mirror-symmetric left to right, so exciting it from the right is the same
    network seen in a mirror.  The undirected layout is oriented from the
    sources by :func:`orient`.

    Parameters
    ----------
    side : {"left", "right"}
        Where the pulses enter.
    excite : {"middle", "all"}
        One source at the middle terminal (``rows`` odd), or every terminal of
        that side, struck together.

    Examples
    --------
    >>> G = honeycomb(3, 4)
    >>> [n for n, k in G.nodes(data="kind") if k == "source"]
    ['L.1']
    >>> sorted(n for n, k in G.nodes(data="kind") if k == "exit")
    ['R.0', 'R.1', 'R.2']
    """
    nr, nc = _count("rows", rows, 1), _count("cols", cols, 1)
    a = _angle("alpha_deg", alpha_deg)
    nb, nlead = _count("branch_beads", branch_beads), _count("lead_beads", lead_beads)
    nl = nb if link_beads is None else _count("link_beads", link_beads)
    if side not in ("left", "right"):
        raise GranularGraphError(f"side must be 'left' or 'right', got {side!r}")
    if excite not in ("middle", "all"):
        raise GranularGraphError(f"excite must be 'middle' or 'all', got {excite!r}")
    if excite == "middle" and nr % 2 == 0:
        raise GranularGraphError(f"excite='middle' needs an odd number of rows, got rows={nr}")
    b = _bead(bead)
    d = b.diameter
    ld, lh, llead = (nb + 1) * d, (nl + 1) * d, (nlead + 1) * d
    dx, h = ld * math.cos(a), ld * math.sin(a)
    period = dx + lh
    U = nx.Graph(bead=b, name=f"honeycomb({nr}, {nc}, alpha_deg={alpha_deg}, branch_beads={nb}, {side})")

    def ys(c):  # even columns: rows junctions, odd: rows - 1, centred on y = 0
        count = nr if c % 2 == 0 else nr - 1
        return [(2 * i + (c % 2) - (nr - 1)) * h for i in range(count)]

    x0 = llead
    for c in range(nc + 1):
        for i, y in enumerate(ys(c)):
            if c < nc:  # the split-side junction of column c
                U.add_node(f"B.{c}.{i}", pos=(x0 + c * period, y))
            if c > 0:  # the merge-side junction of column c, a link before B.c
                U.add_node(f"A.{c}.{i}", pos=(x0 + c * period - lh, y))
                if c < nc:
                    U.add_edge(f"A.{c}.{i}", f"B.{c}.{i}", n_beads=nl)
    for c in range(nc):
        targets = {round(y / h): i for i, y in enumerate(ys(c + 1))}
        for i, y in enumerate(ys(c)):
            for step in (-1, 1):
                j = targets.get(round(y / h) + step)
                if j is not None:
                    U.add_edge(f"B.{c}.{i}", f"A.{c + 1}.{j}", n_beads=nb)
    span = (nr - 1) * 2 * h or 1.0
    for i, y in enumerate(ys(0)):
        U.add_node(f"L.{i}", pos=(0.0, y), r=y / span if nr > 1 else 0.0)
        U.add_edge(f"L.{i}", f"B.0.{i}", n_beads=nlead)
    for i, y in enumerate(ys(nc)):
        xa = x0 + nc * period - lh
        U.add_node(f"R.{i}", pos=(xa + llead, y), r=y / span if nr > 1 else 0.0)
        U.add_edge(f"A.{nc}.{i}", f"R.{i}", n_beads=nlead)
    terminals = [n for n in U if n.startswith("L." if side == "left" else "R.")]
    if side == "right" and U.degree(terminals[0]) != 1:  # pragma: no cover - guarded by construction
        raise GranularGraphError("honeycomb: right terminals must have one chain")
    if excite == "middle":
        terminals = [terminals[len(terminals) // 2]]
    for s in terminals:
        U.nodes[s]["time"] = 0.0
    return orient(U, terminals)


def focusing(
    levels: int = 3,
    alpha_deg: float = 35.0,
    branch_beads: int = 6,
    entry_beads: int = 10,
    exit_beads: int = 10,
    *,
    link_beads: int | None = None,
    lead_beads: int = 10,
    multi_source: bool = False,
    bead: Bead | None = None,
) -> nx.DiGraph:
    """A lens: the seed's network of ``levels`` levels spreads a pulse, its mirror image
    gathers it back into one exit chain.

    The expanding half is :func:`paper_network` without its exits; each of its
    N + 1 last lattice nodes is joined by a link of ``link_beads`` to its mirror
    image, and the mirrored source end becomes the exit (``exit``, after
    ``exit_beads``).  With ``multi_source=True`` only the gathering half is
    kept: N + 1 synchronised sources ``source.j`` feed it through lead chains of
    ``lead_beads`` (strikers on an arc of the lattice's last level), and the
    lens focuses their pulses.  Node ids of the mirror half end in ``'``.

    Examples
    --------
    >>> G = focusing(2)
    >>> [n for n, k in G.nodes(data="kind") if k == "exit"]
    ['exit']
    >>> H = focusing(2, multi_source=True)
    >>> sorted(n for n, k in H.nodes(data="kind") if k == "source")
    ['source.0', 'source.1', 'source.2']
    """
    n = _count("levels", levels, 1)
    nb = _count("branch_beads", branch_beads)
    nl = nb if link_beads is None else _count("link_beads", link_beads)
    nx_, nlead = _count("exit_beads", exit_beads), _count("lead_beads", lead_beads)
    half = paper_network(n, alpha_deg, nb, entry_beads, 0, link_beads=nl, bead=bead)
    b = half.graph["bead"]
    d = b.diameter
    last = [f"node.{n}.{j}" for j in range(n + 1)]
    mirror_x = half.nodes[last[0]]["pos"][0] + 0.5 * (nl + 1) * d
    U = nx.Graph(bead=b, name=f"focusing({n}, alpha_deg={alpha_deg}, branch_beads={nb}"
                             f"{', multi_source' if multi_source else ''})")
    keep = [v for v in half if not v.startswith("exit.") and v != "source"]
    for v in keep:
        x, y = half.nodes[v]["pos"]
        if not multi_source:
            U.add_node(v, pos=(x, y))
        U.add_node(v + "'", pos=(2.0 * mirror_x - x, y))
    for u, v, data in half.edges(data=True):
        if u in keep and v in keep:
            if not multi_source:
                U.add_edge(u, v, **data)
            U.add_edge(u + "'", v + "'", **data)
    s0 = half.nodes["split.0.0"]["pos"]
    U.add_node("exit", pos=(2.0 * mirror_x - s0[0] + (nx_ + 1) * d, 0.0), r=0.0)
    U.add_edge("split.0.0'", "exit", n_beads=nx_)
    if multi_source:
        sources = []
        for j, v in enumerate(last):
            x, y = U.nodes[v + "'"]["pos"]
            src = f"source.{j}"
            U.add_node(src, pos=(x - (nlead + 1) * d, y), time=0.0)
            U.add_edge(src, v + "'", n_beads=nlead)
            sources.append(src)
    else:
        U.add_node("source", pos=(0.0, 0.0))
        U.add_edge("source", "split.0.0", n_beads=half.edges["source", "split.0.0"]["n_beads"])
        for v in last:
            U.add_edge(v, v + "'", n_beads=nl)
        sources = ["source"]
    return orient(U, sources)


def assign_beads(G: nx.DiGraph, beads) -> nx.DiGraph:
    """A copy of ``G`` with chains of other beads: mixed materials per edge.

    Parameters
    ----------
    G : networkx.DiGraph
        A valid scene.
    beads : dict or callable
        ``(u, v) -> Bead`` for the chains to change, or ``f(u, v, data) -> Bead | None``
        (None keeps the chain's bead).  A bead of another diameter must still close
        the chain's geometry, so in practice materials change and sizes stay.

    Examples
    --------
    >>> from granular_graph.materials import Bead, VEROCLEAR
    >>> G = assign_beads(paper_network(2), lambda u, v, d: Bead(VEROCLEAR, 0.0095) if u.startswith("split.1") else None)
    >>> sorted({d["bead"].material.name for _, _, d in G.edges(data=True) if "bead" in d})
    ['veroclear']
    """
    H = G.copy()
    if callable(beads):
        chosen = {(u, v): beads(u, v, d) for u, v, d in H.edges(data=True)}
    elif isinstance(beads, dict):
        chosen = dict(beads)
        for e in chosen:
            if not H.has_edge(*e):
                raise GranularGraphError(f"assign_beads: {e!r} is not a chain of the scene")
    else:
        raise GranularGraphError("assign_beads: give a dict (u, v) -> Bead or a function (u, v, data) -> Bead")
    for e, b in chosen.items():
        if b is not None:
            H.edges[e]["bead"] = _bead(b)
    return validate(H)


BUILDERS: dict[str, Callable[..., nx.DiGraph]] = {
    f.__name__: f for f in (chain, corner, y_split, y_merge, paper_network, honeycomb, focusing)
}
"""Builders a scene file may name under ``[network] builder``."""

_TOP_KEYS = ("network", "nodes", "edges", "bead", "source")
_SOURCE_KEYS = ("amplitude", "striker_velocity", "time")
_NODE_KEYS = ("id", "kind", "pos", "r") + _SOURCE_KEYS
_EDGE_KEYS = ("u", "v", "n_beads", "bead")
_MATERIAL_KEYS = ("name", "density", "youngs_modulus", "poisson_ratio", "source")


def _table(where: str, value) -> dict:
    if not isinstance(value, dict):
        raise SceneError(f"{where} must be a table, got {value!r}")
    return value


def _unknown(where: str, table: dict, valid) -> None:
    for key in table:
        if key not in valid:
            raise SceneError(f"{where}.{key}: unknown key; valid keys: {', '.join(valid)}")


def _spec_bead(where: str, spec) -> Bead:
    spec = _table(where, spec)
    _unknown(where, spec, ("material", "diameter"))
    mat = spec.get("material", DEFAULT_BEAD.material.name)
    try:
        if isinstance(mat, dict):
            _unknown(f"{where}.material", mat, _MATERIAL_KEYS)
            material = Material(**{"name": "custom", **mat})
        else:
            material = get_material(mat)
        return Bead(material, spec.get("diameter", DEFAULT_BEAD.diameter))
    except (GranularGraphError, TypeError) as exc:
        raise SceneError(f"{where}: {exc}") from None


def _from_builder(spec: dict, bead: Bead | None) -> nx.DiGraph:
    net = _table("network", spec)
    if "builder" not in net:
        raise SceneError(f"network.builder is missing; valid builders: {', '.join(BUILDERS)}")
    name = net["builder"]
    if name not in BUILDERS:
        raise SceneError(f"network.builder = {name!r} is unknown; valid builders: {', '.join(BUILDERS)}")
    builder = BUILDERS[name]
    params = [p for p in inspect.signature(builder).parameters if p != "bead"]
    kwargs = {k: v for k, v in net.items() if k != "builder"}
    for key in kwargs:
        if key not in params:
            raise SceneError(f"network.{key}: not a parameter of {name}; valid: {', '.join(params)}")
    try:
        return builder(**kwargs, bead=bead)
    except TypeError as exc:  # a required parameter is missing
        raise SceneError(f"network ({name}): {exc}") from None


def _from_lists(spec: dict, bead: Bead | None) -> nx.DiGraph:
    G = nx.DiGraph(bead=bead or DEFAULT_BEAD, name=spec.get("name", "scene"))
    nodes = spec.get("nodes")
    if not isinstance(nodes, list) or not nodes:
        raise SceneError("nodes must be a non-empty list of tables ([[nodes]])")
    for i, node in enumerate(nodes):
        where = f"nodes[{i}]"
        node = _table(where, node)
        _unknown(where, node, _NODE_KEYS)
        for key in ("id", "kind", "pos"):
            if key not in node:
                raise SceneError(f"{where}.{key} is missing")
        if node["id"] in G:
            raise SceneError(f"{where}.id = {node['id']!r} is used twice")
        attrs = {k: v for k, v in node.items() if k != "id"}
        if isinstance(attrs["pos"], list):
            attrs["pos"] = tuple(attrs["pos"])
        G.add_node(node["id"], **attrs)
    edges = spec.get("edges")
    if not isinstance(edges, list):
        raise SceneError("edges must be a list of tables ([[edges]])")
    for i, edge in enumerate(edges):
        where = f"edges[{i}]"
        edge = _table(where, edge)
        _unknown(where, edge, _EDGE_KEYS)
        for key in ("u", "v", "n_beads"):
            if key not in edge:
                raise SceneError(f"{where}.{key} is missing")
        for key in ("u", "v"):
            if edge[key] not in G:
                raise SceneError(f"{where}.{key} = {edge[key]!r} is not the id of any node")
        if G.has_edge(edge["u"], edge["v"]):
            raise SceneError(f"{where}: chain {edge['u']!r} -> {edge['v']!r} is given twice")
        attrs = {"n_beads": edge["n_beads"]}
        if "bead" in edge:
            attrs["bead"] = _spec_bead(f"{where}.bead", edge["bead"])
        G.add_edge(edge["u"], edge["v"], **attrs)
    return validate(G)


def from_spec(spec: dict[str, Any]) -> nx.DiGraph:
    """Build a validated scene from a dict shaped like a scene file.

    Parameters
    ----------
    spec : dict
        Either ``network`` (``builder`` plus the builder's keyword arguments)
        or ``nodes`` and ``edges`` lists; optional ``bead`` (``material`` preset
        name or a table of material properties, ``diameter``) and ``source``
        (``striker_velocity`` or ``amplitude``, and ``time``) applied to every
        source that does not set its own.

    Raises
    ------
    SceneError
        Naming the offending key, e.g. ``network.alpha``.

    Examples
    --------
    >>> G = from_spec({"network": {"builder": "chain", "n_beads": 5},
    ...                "source": {"amplitude": 10.0}})
    >>> G.nodes["source"]["amplitude"]
    10.0
    >>> from_spec({"network": {"builder": "chain", "beads": 5}})
    Traceback (most recent call last):
    ...
    granular_graph.errors.SceneError: network.beads: not a parameter of chain; valid: n_beads
    """
    spec = _table("scene", spec)
    _unknown("scene", spec, _TOP_KEYS + ("name",))
    bead = _spec_bead("bead", spec["bead"]) if "bead" in spec else None
    has_net, has_lists = "network" in spec, "nodes" in spec or "edges" in spec
    if has_net == has_lists:
        raise SceneError("a scene needs either a [network] table or [[nodes]] and [[edges]] lists, not both")
    try:
        G = _from_builder(spec["network"], bead) if has_net else _from_lists(spec, bead)
    except SceneError:
        raise
    except GranularGraphError as exc:
        where = "network" if has_net else "scene"
        raise SceneError(f"{where}: {exc}") from None
    if "source" in spec:
        src = _table("source", spec["source"])
        _unknown("source", src, _SOURCE_KEYS)
        try:
            check_excitation("source", **src)
        except GranularGraphError as exc:
            raise SceneError(str(exc)) from None
        for s in sources(G):
            data = G.nodes[s]
            if not any(k in data for k in ("amplitude", "striker_velocity")):
                data.update({k: v for k, v in src.items() if k != "time"})
            if "time" in src and "time" not in data:
                data["time"] = src["time"]
    return G


def load_scene(path: str | Path) -> nx.DiGraph:
    """Read a TOML scene file and return the validated scene.

    Raises
    ------
    SceneError
        If the file is missing or unreadable, is not valid TOML, or has a bad key.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise SceneError(f"scene file {str(p)!r}: {exc.strerror or exc}") from None
    try:
        spec = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"scene file {str(p)!r} is not valid TOML: {exc}") from None
    try:
        G = from_spec(spec)
    except SceneError as exc:
        raise SceneError(f"scene file {str(p)!r}: {exc}") from None
    G.graph.setdefault("name", p.stem)
    if G.graph.get("name") == "scene":
        G.graph["name"] = p.stem
    return G
