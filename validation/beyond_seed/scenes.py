"""The scene classes of the "beyond the seed's network" comparison, one place for every script.

Each class is a list of :class:`Case`: a scene, the DEM options it is measured with
(the issue's reference runs: 3d at 0.44 m/s for networks, 2d for single junctions),
and a label.  ``quick=True`` keeps the cheapest few of each class (smoke tests).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import networkx as nx

from granular_graph.builders import add_chain, corner, focusing, honeycomb, paper_network
from granular_graph.materials import DEFAULT_BEAD, Bead, get_material
from granular_graph.network import validate


@dataclass
class Case:
    label: str
    cls: str
    graph: nx.DiGraph
    dem: dict = field(default_factory=dict)


def k_way_split(k: int, alpha_deg: float, entry_beads: int = 20, branch_beads: int = 20) -> nx.DiGraph:
    """A split into ``k`` branches spread evenly over +-alpha (k = 3: -alpha, 0, +alpha)."""
    G = nx.DiGraph(bead=DEFAULT_BEAD, name=f"{k}-way split at +-{alpha_deg}")
    G.add_node("source", kind="source", pos=(0.0, 0.0))
    add_chain(G, "source", 0.0, entry_beads, "split", node="split")
    for j in range(k):
        a = math.radians(alpha_deg) * (1.0 - 2.0 * j / (k - 1))
        add_chain(G, "split", a, branch_beads, "exit", node=f"exit.{j}", attrs={"r": 0.5 - j / (k - 1)})
    return validate(G)


def asymmetric_split(up_deg: float = 30.0, down_deg: float = 50.0, n: int = 20) -> nx.DiGraph:
    """A two-way split with unequal bends."""
    G = nx.DiGraph(bead=DEFAULT_BEAD, name=f"split at +{up_deg}/-{down_deg}")
    G.add_node("source", kind="source", pos=(0.0, 0.0))
    add_chain(G, "source", 0.0, n, "split", node="split")
    add_chain(G, "split", math.radians(up_deg), n, "exit", node="exit.upper", attrs={"r": 0.5})
    add_chain(G, "split", -math.radians(down_deg), n, "exit", node="exit.lower", attrs={"r": -0.5})
    return validate(G)


def interface(material: str, n: int = 20) -> nx.DiGraph:
    """A straight steel chain into a chain of ``material`` beads of the same diameter."""
    other = Bead(get_material(material), DEFAULT_BEAD.diameter)
    G = nx.DiGraph(bead=DEFAULT_BEAD, name=f"steel -> {material}")
    G.add_node("source", kind="source", pos=(0.0, 0.0))
    # The schema has no straight joint kind: a corner of a microradian (its backing wall is
    # left out by the runs, corner_backing=False) joins the two chains.
    add_chain(G, "source", 0.0, n, "corner", node="joint")
    add_chain(G, "joint", 1e-6, n, "exit", node="exit", bead=other, junction_bead=other, attrs={"r": 0.0})
    return validate(G)


def cases(quick: bool = False) -> list[Case]:
    out: list[Case] = []
    paper = [(n, a, nb) for nb in (6, 16) for n in (2, 4, 6) for a in (30.0, 35.0, 45.0, 55.0)]
    if quick:
        paper = [(2, 35.0, 6), (3, 45.0, 16)]
    for n, a, nb in paper:
        out.append(Case(f"paper N={n} {a:g} deg {nb}-bead", "paper", paper_network(n, a, nb)))
    hc = [(3, 4, 6), (3, 4, 8), (5, 6, 8), (5, 4, 6)] if not quick else [(3, 4, 6)]
    for r, c, nb in hc:
        out.append(Case(f"honeycomb {r}x{c} {nb}-bead point", "honeycomb point", honeycomb(r, c, branch_beads=nb)))
        out.append(Case(f"honeycomb {r}x{c} {nb}-bead plane", "honeycomb plane",
                        honeycomb(r, c, branch_beads=nb, excite="all")))
    for n in ((2, 3, 4) if not quick else (2,)):
        out.append(Case(f"focusing N={n} 8-bead", "focusing single", focusing(n, branch_beads=8)))
        out.append(Case(f"focusing N={n} 8-bead multi", "focusing multi", focusing(n, branch_beads=8, multi_source=True)))
    for a in ((60.0, 65.0, 70.0) if not quick else (60.0,)):
        out.append(Case(f"3-way split +-{a:g}", "3-way split", k_way_split(3, a), {"mode": "2d", "exit": "extend"}))
    for a in ((35.0, 45.0, 55.0, 60.0, 65.0, 70.0, 75.0, 80.0, 85.0) if not quick else (45.0, 70.0)):
        out.append(Case(f"corner {a:g}", "corner", corner(a, 20, 20), {"mode": "2d", "exit": "extend"}))
    for m in (("brass", "aluminium_6061", "ptfe", "soda_lime_glass") if not quick else ("ptfe",)):
        out.append(Case(f"steel -> {m}", "interface", interface(m),
                        {"mode": "2d", "exit": "extend", "corner_backing": False}))
    out.append(Case("asymmetric split +30/-50", "asymmetric split", asymmetric_split(),
                    {"mode": "2d", "exit": "extend"}))
    return out
