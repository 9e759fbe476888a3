"""orient(): the DAG of first arrivals of an undirected layout; honeycomb() built on it."""

import networkx as nx
import pytest

from granular_graph.errors import GranularGraphError
from granular_graph.propagation import propagate
from granular_graph.topologies import add_chain, focusing, from_spec, honeycomb, orient, paper_network


def undirected(G):
    U = nx.Graph(bead=G.graph["bead"])
    for n, d in G.nodes(data=True):
        U.add_node(n, **{k: v for k, v in d.items() if k != "kind"})
    for u, v, d in G.edges(data=True):
        U.add_edge(u, v, **d)
    return U


@pytest.mark.parametrize("levels", [1, 2, 3, 5])
def test_orienting_the_paper_network_from_its_source_gives_it_back(levels):
    G = paper_network(levels, alpha_deg=37.0, branch_beads=8)
    H = orient(undirected(G), ["source"])
    assert set(H.edges) == set(G.edges)
    assert all(H.nodes[n]["kind"] == G.nodes[n]["kind"] for n in G)


def test_orienting_from_the_other_end_reverses_a_chain():
    G = paper_network(1)
    U = undirected(G)
    H = orient(U, ["exit.0"])  # struck at an exit, the pulse runs back to the source end
    assert H.has_edge("node.1.0", "exit.0") is False and H.has_edge("exit.0", "node.1.0")
    assert H.nodes["source"]["kind"] == "exit"


def test_chains_no_leading_pulse_can_enter_are_left_out():
    """From the middle of one side, the lattice's backward diagonals (a turn of
    180 - 2 alpha > 90 degrees) carry no leading pulse."""
    G = honeycomb(3, 4)
    assert "L.0" not in G and "L.2" not in G
    assert G.nodes["L.1"]["kind"] == "source"


def test_honeycomb_excited_from_either_side_is_the_same_network_in_a_mirror():
    left = propagate(honeycomb(5, 6, side="left"))
    right = propagate(honeycomb(5, 6, side="right"))
    for j in range(5):
        a, b = left.exit(f"R.{j}"), right.exit(f"L.{j}")
        assert a.log_amplitude == pytest.approx(b.log_amplitude, rel=1e-12)
        assert a.time == pytest.approx(b.time, rel=1e-12)
        assert a.r == pytest.approx(b.r)


def test_honeycomb_from_a_point_matches_the_paper_network_in_the_middle():
    # Three rows, four columns: the middle path is the paper network's N = 4 middle path.
    hc = propagate(honeycomb(3, 4, branch_beads=6), amplitude=1.0).exit("R.1")
    pn = propagate(paper_network(4, branch_beads=6), amplitude=1.0).exit("exit.2")
    assert hc.log_amplitude == pytest.approx(pn.log_amplitude, rel=1e-12)
    assert hc.path == pn.path


def test_a_plane_wave_recombines_more_than_a_point_impact():
    point = propagate(honeycomb(3, 4, excite="middle"), amplitude=1.0).exit("R.1")
    plane = propagate(honeycomb(3, 4, excite="all"), amplitude=1.0).exit("R.1")
    assert plane.amplitude > point.amplitude and plane.path["M"] >= point.path["M"]


def test_honeycomb_loads_from_a_scene_spec():
    G = from_spec({"network": {"builder": "honeycomb", "rows": 3, "cols": 2, "side": "right"}})
    assert [n for n, k in G.nodes(data="kind") if k == "source"] == ["R.1"]


@pytest.mark.parametrize("kwargs, match", [({"rows": 2}, "odd number of rows"), ({"side": "top"}, "side must be"),
                                           ({"excite": "some"}, "excite must be"), ({"cols": 0}, "cols")])
def test_bad_honeycomb_arguments_name_the_argument(kwargs, match):
    with pytest.raises(GranularGraphError, match=match):
        honeycomb(**kwargs)


def test_orient_refuses_a_source_with_two_chains_and_a_crossing_junction():
    U = undirected(paper_network(2))
    with pytest.raises(GranularGraphError, match="source 'split.0.0' has 3 chains"):
        orient(U, ["split.0.0"])
    import math

    X = nx.Graph()
    X.add_node("c", pos=(0.0, 0.0))
    for name, angle in {"a": 160.0, "b": 200.0, "e": 20.0, "f": -20.0}.items():
        add_chain(X, "c", math.radians(angle), 10, node=name)
    with pytest.raises(GranularGraphError, match="node 'c': first pulses arrive by 2 chains and leave by 2"):
        orient(X, ["a", "b"])


@pytest.mark.parametrize("levels", [1, 2, 4])
def test_focusing_lens_spreads_and_recombines_onto_one_exit(levels):
    G = focusing(levels, branch_beads=8)
    res = propagate(G, amplitude=40.0)
    (row,) = res.exits
    assert row.node == "exit" and row.path["M"] >= levels  # every gathering level recombines
    # the gathering half is the mirror image: at each level mirror chains carry equal pulses
    for (u, v), pulses in res.chains.items():
        if u.endswith("'") and v.endswith("'"):
            ym = (-G.nodes[u]["pos"][1], -G.nodes[v]["pos"][1])
            twin = next(((a, b) for a, b in G.edges if (G.nodes[a]["pos"][1], G.nodes[b]["pos"][1]) == ym
                         and G.nodes[a]["pos"][0] == G.nodes[u]["pos"][0]
                         and G.nodes[b]["pos"][0] == G.nodes[v]["pos"][0]), None)
            if twin is not None:
                assert res.chains[twin][0].log_amplitude == pytest.approx(pulses[0].log_amplitude, rel=1e-12)


def test_multi_source_lens_focuses_synchronised_strikers():
    G = focusing(3, multi_source=True)
    srcs = [n for n, k in G.nodes(data="kind") if k == "source"]
    assert len(srcs) == 4 and all(G.nodes[s]["time"] == 0.0 for s in srcs)
    row = propagate(G, amplitude=40.0).exit("exit")
    assert row.path["M"] >= 2  # the synchronised pulses recombine on the way in
    # the seed's T_M > 1: the focused pulse beats the 40 N of any single striker's path through splits
    assert row.amplitude > 40.0 * 0.5


def test_focusing_loads_from_a_scene_spec():
    G = from_spec({"network": {"builder": "focusing", "levels": 2, "multi_source": True}})
    assert sum(k == "source" for _, k in G.nodes(data="kind")) == 3


def test_mixed_material_chains_propagate_with_the_general_coefficients():
    from granular_graph.materials import VEROCLEAR, Bead
    from granular_graph.topologies import assign_beads

    soft = Bead(VEROCLEAR, 0.0095)
    G = assign_beads(paper_network(2), lambda u, v, d: soft if v.startswith("exit") else None)
    res = propagate(G, amplitude=10.0)
    steel = propagate(paper_network(2), amplitude=10.0)
    # into softer, lighter beads the particle force drops and the pulse slows
    assert all(a.amplitude < b.amplitude and a.time > b.time for a, b in zip(res.exits, steel.exits))
    with pytest.raises(GranularGraphError, match="is not a chain of the scene"):
        assign_beads(paper_network(2), {("source", "exit.0"): soft})
