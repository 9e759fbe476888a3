"""Orientation of an undirected layout: the DAG its first pulses travel.

Contract
--------
:func:`orient` takes an embedded undirected layout (a :class:`networkx.Graph`
whose nodes have ``pos``) and the nodes where pulses enter, and returns the
validated scene (a :class:`networkx.DiGraph`) whose chains point the way the
first leading pulse through each travels, with node kinds derived from the
directed degrees.  Builders of layouts that are undirected by nature
(:func:`~granular_graph.builders.honeycomb`,
:func:`~granular_graph.builders.focusing`) end with it.

Examples
--------
A bent path struck at either end is directed away from the struck end:

>>> import math
>>> import networkx as nx
>>> from granular_graph.builders import add_chain
>>> U = nx.Graph()
>>> U.add_node("a", pos=(0.0, 0.0))
>>> add_chain(U, add_chain(U, "a", 0.0, 6, node="b"), math.radians(30.0), 6, node="c")
'c'
>>> G = orient(U, ["c"])
>>> sorted(G.edges), G.nodes["b"]["kind"]
([('b', 'a'), ('c', 'b')], 'corner')
"""

from __future__ import annotations

import heapq
import math

import networkx as nx

from .errors import GranularGraphError
from .materials import DEFAULT_BEAD, Bead
from .network import kind_for, validate
from .solitary import wave_speed

__all__ = ["orient"]


def orient(U: nx.Graph, sources, *, bead: Bead | None = None, name: str | None = None) -> nx.DiGraph:
    """The DAG of first arrivals of an embedded undirected layout.

    A leading pulse leaves every source along its one chain and, at every
    junction, can go on into any chain that bends by less than 90 degrees from
    the one it came by (a sharper turn transmits no forward momentum).  Each
    chain is directed the way the first pulse through it travels (Dijkstra over
    (node, incoming chain) states, with travel times L / V at one amplitude for
    every chain's beads, so mixed beads order correctly); chains no leading
    pulse can enter are left out, and so are nodes left without a chain.  Kinds
    follow from the directed degrees by the schema's degree rules
    (:func:`~granular_graph.network.kind_for`): in 0 a source, out 0 an exit,
    in 1 a split or corner, in >= 2 and out 1 a merge.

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
    speed = {}  # one wave speed a bead kind, not one a chain
    for u, v, d in U.edges(data=True):
        b = d.get("bead", default)
        if b not in speed:
            speed[b] = wave_speed(b, 1.0)
        cost[u, v] = cost[v, u] = unit(u, v)[2] / speed[b]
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
        kind = kind_for(n_in, n_out)  # the schema's one table of degree rules
        if kind is None and n_out == 0:
            raise GranularGraphError(
                f"node {n!r}: first pulses arrive by {n_in} chains and none leaves; add an exit chain"
            )
        if kind is None:
            raise GranularGraphError(
                f"node {n!r}: first pulses arrive by {n_in} chains and leave by {n_out}; a junction is a "
                "split or a merge (separate it into a merge followed by a split)"
            )
        G.nodes[n]["kind"] = kind
        if kind != "exit":
            G.nodes[n].pop("r", None)
    return validate(G)
