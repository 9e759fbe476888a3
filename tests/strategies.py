"""Hypothesis strategies of random *valid* scenes, built from exact geometry.

Three families: random trees of corners and symmetric splits; "diamonds" whose
two paths meet at a merge (mirror images, or deliberately unequal); and the
seed's paper network with random parameters.
"""

from __future__ import annotations

import math

import networkx as nx
from hypothesis import assume
from hypothesis import strategies as st

from granular_graph.materials import DEFAULT_BEAD
from granular_graph.errors import GeometryError
from granular_graph.network import validate
from granular_graph.topologies import add_chain, paper_network

beads = st.integers(min_value=1, max_value=30)


class _Builder:
    def __init__(self):
        self.G = nx.DiGraph(bead=DEFAULT_BEAD, name="random")
        self.count = 0

    def node(self, kind, pos):
        self.count += 1
        n = f"{kind}{self.count}"
        self.G.add_node(n, kind=kind, pos=pos)
        return n

    def chain(self, u, heading, n_beads, kind):
        self.count += 1
        return add_chain(self.G, u, heading, n_beads, kind, node=f"{kind}{self.count}")


def _valid(G):
    """``validate(G)``; a random tree whose branches cross or touch is not a scene: draw another."""
    try:
        return validate(G)
    except GeometryError:
        assume(False)


@st.composite
def trees(draw, max_depth=4):
    """A source, then a random tree of corners (bends 5..85 deg) and splits (30..85 deg)."""
    b = _Builder()
    s = b.node("source", (0.0, 0.0))

    def grow(u, heading, depth):
        choice = "exit" if depth >= max_depth else draw(st.sampled_from(["exit", "corner", "split"]))
        if choice == "exit":
            b.chain(u, heading, draw(beads), "exit")
        elif choice == "corner":
            bend = math.radians(draw(st.floats(5.0, 85.0))) * draw(st.sampled_from([-1.0, 1.0]))
            c = b.chain(u, heading, draw(beads), "corner")
            grow(c, heading + bend, depth + 1)
        else:
            alpha = math.radians(draw(st.floats(30.0, 85.0)))
            sp = b.chain(u, heading, draw(beads), "split")
            grow(sp, heading + alpha, depth + 1)
            grow(sp, heading - alpha, depth + 1)

    grow(s, 0.0, 0)
    return _valid(b.G)


@st.composite
def diamonds(draw, equal: bool = True):
    """Source -> split(+-alpha) -> two paths -> merge at +-gamma -> exit.

    ``equal``: the paths are mirror images (corners), so equal pulses meet.
    Otherwise the upper node is a split (one branch to an extra exit) and the
    lower one a corner, so unequal pulses meet.  Returns ``(G, alpha, gamma)``.
    """
    alpha = math.radians(draw(st.floats(30.0, 60.0)))
    n1, n2 = draw(beads), draw(beads)
    s_gamma = (n1 + 1) * math.sin(alpha) / (n2 + 1)
    assume(s_gamma <= 1.0)
    gamma = math.asin(s_gamma)
    assume(math.radians(30.0) <= gamma and alpha + gamma < math.radians(88.0))
    if not equal:
        assume(abs(alpha + gamma - math.radians(45.0)) > math.radians(1.0))  # T_S(b) == T_C(b) at 45
    b = _Builder()
    s = b.node("source", (0.0, 0.0))
    sp = b.chain(s, 0.0, draw(beads), "split")
    merge = None
    for sign in (1.0, -1.0):
        kind = "corner" if equal or sign < 0 else "split"
        mid = b.chain(sp, sign * alpha, n1, kind)
        if merge is None:
            merge = b.chain(mid, -sign * gamma, n2, "merge")
        else:
            b.G.add_edge(mid, merge, n_beads=n2)
        if kind == "split":  # the other branch of the upper split, symmetric about +alpha
            b.chain(mid, alpha + (alpha + gamma), draw(beads), "exit")
    x, y = b.G.nodes[merge]["pos"]
    b.G.nodes[merge]["pos"] = (x, 0.0)  # remove round-off: the merge sits on the axis
    b.chain(merge, 0.0, draw(beads), "exit")
    return validate(b.G), alpha, gamma


@st.composite
def paper_networks(draw):
    return paper_network(
        draw(st.integers(1, 6)),
        alpha_deg=draw(st.floats(30.0, 45.0)),
        branch_beads=draw(beads),
        entry_beads=draw(beads),
        exit_beads=draw(beads),
        link_beads=draw(st.integers(0, 20)),
    )


scenes = st.one_of(trees(), diamonds().map(lambda t: t[0]), diamonds(equal=False).map(lambda t: t[0]), paper_networks())
