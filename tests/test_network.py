"""Validation of the scene schema: one test per error, each naming the culprit."""

import math

import networkx as nx
import pytest

from granular_graph.errors import (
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
from granular_graph.materials import DEFAULT_BEAD, VEROCLEAR, Bead
from granular_graph.network import junction_angles, validate
from granular_graph.topologies import add_chain, chain, corner, paper_network, y_split

D = DEFAULT_BEAD.diameter


def straight():
    G = nx.DiGraph()
    G.add_node("s", kind="source", pos=(0.0, 0.0))
    add_chain(G, "s", 0.0, 10, "exit", node="e")
    return G


def test_valid_scene_is_returned_unchanged():
    G = straight()
    assert validate(G) is G


def test_cycle_is_refused_and_named():
    G = nx.DiGraph()
    for n, p in (("a", (0, 0)), ("b", (1, 0)), ("c", (0, 1))):
        G.add_node(n, kind="corner", pos=p)
    G.add_edges_from([("a", "b"), ("b", "c"), ("c", "a")], n_beads=1)
    with pytest.raises(CycleError, match=r"cycle 'a' -> 'b' -> 'c' -> 'a'"):
        validate(G)


def test_unknown_kind_is_refused_with_the_valid_kinds():
    G = straight()
    G.nodes["e"]["kind"] = "sink"
    with pytest.raises(NodeKindError, match=r"node 'e' has kind='sink'; valid kinds: source, split"):
        validate(G)


def test_kind_that_contradicts_the_degree_is_refused():
    G = straight()
    G.nodes["e"]["kind"] = "merge"
    with pytest.raises(NodeKindError, match=r"node 'e' is a merge with in-degree 1 and out-degree 0.*fits: exit"):
        validate(G)


def test_missing_n_beads_is_refused():
    G = straight()
    del G.edges["s", "e"]["n_beads"]
    with pytest.raises(ChainLengthError, match=r"chain 's' -> 'e' has no 'n_beads'"):
        validate(G)


def test_negative_n_beads_is_refused():
    G = straight()
    G.edges["s", "e"]["n_beads"] = -3
    with pytest.raises(ChainLengthError, match=r"n_beads=-3; give an integer >= 0"):
        validate(G)


@pytest.mark.parametrize("value", [10.5, 10.0, "10", True])
def test_non_integer_n_beads_is_refused(value):
    G = straight()
    G.edges["s", "e"]["n_beads"] = value
    with pytest.raises(ChainLengthError, match=r"chain 's' -> 'e' has n_beads="):
        validate(G)


def test_missing_position_is_refused():
    G = straight()
    del G.nodes["e"]["pos"]
    with pytest.raises(PositionError, match=r"node 'e' has no 'pos'"):
        validate(G)


@pytest.mark.parametrize("pos", [(math.nan, 0.0), (0.0, math.inf), (1.0,), "ab", None])
def test_non_finite_or_malformed_position_is_refused(pos):
    G = straight()
    G.nodes["e"]["pos"] = pos
    with pytest.raises(PositionError, match=r"node 'e' has pos="):
        validate(G)


def test_chain_that_does_not_close_is_refused_with_the_fitting_count():
    G = straight()
    G.nodes["e"]["pos"] = (13 * D, 0.0)
    with pytest.raises(GeometryError, match=r"chain 's' -> 'e' does not close.*set n_beads = 12"):
        validate(G)


def test_closure_uses_junction_radii_for_mixed_beads():
    G = straight()
    big = Bead(DEFAULT_BEAD.material, 2 * D)
    G.nodes["e"]["bead"] = big
    G.nodes["e"]["pos"] = (D / 2 + 10 * D + D, 0.0)  # R_s + 10 D + R_e
    assert validate(G) is G


def test_corner_without_a_bend_is_refused():
    G = nx.DiGraph()
    G.add_node("s", kind="source", pos=(0.0, 0.0))
    add_chain(G, add_chain(G, "s", 0.0, 4, "corner", node="c"), 0.0, 4, "exit", node="e")
    with pytest.raises(BendAngleError, match=r"corner 'c' has a bend of 0 degrees"):
        validate(G)


@pytest.mark.parametrize("bend_deg", [90.0, 120.0])
def test_bend_of_90_degrees_or_more_is_refused(bend_deg):
    G = corner(40.0, 5, 5)
    G.remove_node("exit")
    add_chain(G, "corner", math.radians(bend_deg), 5, "exit", node="exit")
    with pytest.raises(BendAngleError, match=r"corner 'corner': chain 'corner' -> 'exit' bends by"):
        validate(G)


def test_branches_closer_than_the_seeds_30_degree_limit_overlap():
    with pytest.raises(ClearanceError, match=r"at junction 'split' the first beads of chains"):
        y_split(29.9)
    assert validate(y_split(30.0))  # exactly at the limit the beads just touch


@pytest.mark.parametrize("branches", [3, 40])
def test_clearance_names_the_first_clashing_junction_and_pair_whatever_its_degree(branches, monkeypatch):
    # a fan of `branches` chains 100/branches degrees apart after a clear 35-degree split: the fan's
    # first two branches clash first; junctions of more than 32 chains are searched by a k-d tree
    import granular_graph.network as network

    G = y_split(35.0)
    G.remove_node("exit.upper")
    fan = add_chain(G, "split", math.radians(35.0), 5, "split", node="fan")
    for k in range(branches):
        add_chain(G, fan, math.radians(35.0 - 50.0 + 100.0 * k / (branches - 1)), 5, "exit", node=f"exit.{k}")
    messages = []
    for dense in (network._DENSE_DEGREE, 10**6):
        monkeypatch.setattr(network, "_DENSE_DEGREE", dense)
        with pytest.raises(ClearanceError, match=r"at junction 'fan' the first beads of chains 'fan' -> 'exit.0' "
                                                 r"and 'fan' -> 'exit.1' overlap") as err:
            validate(G)
        messages.append(str(err.value))
    assert messages[0] == messages[1]


def test_source_with_no_outgoing_chain_is_refused():
    G = straight()
    G.add_node("s2", kind="source", pos=(0.0, 1.0))
    with pytest.raises(SourceError, match=r"source 's2' has no outgoing chain"):
        validate(G)


def test_exit_unreachable_from_every_source_is_refused():
    G = straight()
    G.add_node("c", kind="corner", pos=(0.0, 1.0))
    add_chain(G, "c", 0.0, 5, "exit", node="e2")
    with pytest.raises(UnreachableExitError, match=r"exit 'e2' is unreachable from every source.*'c'"):
        validate(G)


@pytest.mark.parametrize("key, value", [("amplitude", 0.0), ("amplitude", -2.0), ("striker_velocity", -0.44),
                                        ("striker_velocity", math.nan)])
def test_non_positive_amplitude_or_striker_velocity_is_refused(key, value):
    G = straight()
    G.nodes["s"][key] = value
    valid = r"> 0 \(N\)" if key == "amplitude" else r"in \[1e-100, 1e100\] \(m/s\)"
    with pytest.raises(ExcitationError, match=rf"source 's': {key} must be a finite number {valid}, got"):
        validate(G)


def test_excitation_on_a_non_source_is_refused():
    G = straight()
    G.nodes["e"]["amplitude"] = 3.0
    with pytest.raises(ExcitationError, match=r"node 'e' is a exit but carries an excitation"):
        validate(G)


def test_not_a_digraph_is_refused():
    with pytest.raises(GranularGraphError, match="networkx.DiGraph"):
        validate(nx.Graph())


def test_all_errors_are_value_errors():
    assert issubclass(GranularGraphError, ValueError)


def test_junction_angles_follow_from_positions():
    G = paper_network(2, alpha_deg=35.0)
    angles = junction_angles(G, "node.2.1")  # the middle merge
    assert sorted(round(math.degrees(a), 9) for a in angles.values()) == [35.0, 35.0]
    assert all(round(math.degrees(a), 9) == 35.0 for a in junction_angles(G, "split.0.0").values())


def test_wall_material_beads_validate_too():
    G = chain(3, bead=Bead(VEROCLEAR, 0.01))
    assert validate(G) is G


def _two_chains(n, second_source, second_exit):
    """Two straight chains of n beads, s1 -> e1 along +x from the origin and s2 -> e2 (positions in D)."""
    D = 0.0095
    G = nx.DiGraph()
    for name, kind, (x, y) in (("s1", "source", (0, 0)), ("e1", "exit", (n + 1, 0)),
                               ("s2", "source", second_source), ("e2", "exit", second_exit)):
        G.add_node(name, kind=kind, pos=(x * D, y * D))
    G.add_edge("s1", "e1", n_beads=n)
    G.add_edge("s2", "e2", n_beads=n)
    return G


def test_chains_crossing_through_one_bead_position_are_refused_naming_both_beads():
    # bead k of a chain sits (k + 1) D from its source: the 5th beads of both chains are at (5D, 0)
    with pytest.raises(GeometryError, match=r"bead 5 of chain 's1' -> 'e1' and bead 5 of chain 's2' -> 'e2' "
                                            r"overlap by 0\.0095 m"):
        validate(_two_chains(9, (5, -5), (5, 5)))


def test_two_junction_beads_at_one_point_are_refused():
    with pytest.raises(GeometryError, match=r"junction bead 'e1' and junction bead 'e2' overlap"):
        validate(_two_chains(2, (3, -3), (3, 0)))  # e2 on top of e1


def test_the_dem_compiler_refuses_overlaps_with_validates_rule():
    # an extension bead of one exit lands on a junction bead of another chain: only the DEM's
    # extra beads overlap, and the message is validate's (network.check_overlaps)
    from granular_graph.dem.geometry import build_model

    G = validate(_two_chains(2, (6, -3), (6, 0)))
    with pytest.raises(GeometryError, match=r"^junction bead 'e2' and extension bead 3 of 'e1' overlap by "):
        build_model(G, exit="extend", extension_beads=5)
