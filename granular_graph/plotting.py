"""Matplotlib figures of scenes and their analytic pass.

Contract
--------
Functions build a :class:`matplotlib.figure.Figure` without pyplot state (safe
on machines with no display) and never change the scene.  Geometry comes from
the graph; colours from a :class:`~granular_graph.propagation.Propagation`.
"""

from __future__ import annotations

import math

import networkx as nx
from matplotlib.collections import PatchCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from .errors import GranularGraphError
from .network import Layout
from .propagation import Propagation

__all__ = ["bead_centres", "plot_network"]


def bead_centres(G: nx.DiGraph) -> list[tuple[str, object, float, float, float]]:
    """Every bead of the scene as ``(what, owner, x, y, radius)``.

    ``what`` is ``"node"`` for a junction bead (``owner`` its id) or ``"chain"``
    for a bead of a chain (``owner`` the ``(u, v)`` edge).  Centres follow the closure rule: along ``u -> v`` the
    k-th bead sits ``R_u + (k + 1/2) D`` from ``u``.

    Examples
    --------
    >>> from granular_graph.topologies import chain
    >>> len(bead_centres(chain(10)))
    12
    """
    L = Layout(G)
    out = [("node", n, *L.pos[n], L.node_bead[n].radius) for n in L.order]
    for e in L.n_beads:
        r = L.edge_bead[e].radius
        out.extend(("chain", e, x, y, r) for x, y in L.chain_beads(*e))
    return out


MAX_PLOT_BEADS = 50_000
"""Beads drawn at the most: every bead is a patch (a paper network of N = 314 would take 4 GB and 90 s)."""


def plot_network(G: nx.DiGraph, result: Propagation, *, title: str | None = None) -> Figure:
    """The scene to scale, every bead coloured by the leading amplitude of its chain.

    Colours are log10 of the leading particle force (so even amplitudes that
    underflow in linear space are shown); junction beads take the largest
    leading amplitude arriving at them (a source its incident amplitude).
    Exits are labelled with their node id and amplitude.

    Examples
    --------
    >>> from granular_graph.topologies import paper_network
    >>> from granular_graph.propagation import propagate
    >>> G = paper_network(2)
    >>> fig = plot_network(G, propagate(G))
    >>> len(fig.axes)   # the network and its colour bar
    2
    """
    beads = G.number_of_nodes() + sum(d.get("n_beads", 0) for _, _, d in G.edges(data=True))
    if beads > MAX_PLOT_BEADS:
        raise GranularGraphError(f"plot_network: the scene has {beads:,} beads; a drawing of every bead is made for "
                                 f"up to {MAX_PLOT_BEADS:,} (about a short-branch paper network of N = 69)")
    log10 = 1.0 / math.log(10.0)
    chain_level = {e: pulses[0].log_amplitude * log10 for e, pulses in result.chains.items()}
    node_level = {s: math.log10(a) for s, (a, _) in result.incident.items()}
    for (u, v), level in chain_level.items():
        node_level[v] = max(node_level.get(v, -math.inf), level)
    patches, values = [], []
    for what, owner, x, y, r in bead_centres(G):
        patches.append(Circle((x, y), r))
        values.append(chain_level[owner] if what == "chain" else node_level[owner])
    fig = Figure(figsize=(9.0, 5.5), layout="constrained")
    ax = fig.add_subplot()
    coll = PatchCollection(patches, cmap="viridis", norm=Normalize(min(values), max(values)), edgecolor="none")
    coll.set_array(values)
    ax.add_collection(coll)
    for row in result.exits:
        ax.annotate(
            f"{row.node}\n{row.amplitude:.3g} N",
            row.pos,
            xytext=(6, 0),
            textcoords="offset points",
            va="center",
            fontsize=7,
        )
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.margins(0.08)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or str(G.graph.get("name", "scene")))
    fig.colorbar(coll, ax=ax, label="log10 leading amplitude (N)", shrink=0.8)
    return fig
