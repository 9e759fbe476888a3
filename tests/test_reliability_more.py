"""Regressions from a second hostile-input pass: each bad input gives one GranularGraphError naming it."""

from concurrent.futures import ProcessPoolExecutor

import networkx as nx
import pytest

from granular_graph.errors import GranularGraphError
from granular_graph.network import validate
from granular_graph.propagation import propagate
from granular_graph.screening import screen
from granular_graph.topologies import add_chain, chain, focusing, from_spec, paper_network, y_split

BASE = {"network": {"builder": "y_split"}}


@pytest.mark.parametrize("value", ["false", "yes", 1, 0, None])
def test_a_flag_given_as_a_string_or_a_number_is_refused_not_read_as_true(value):
    with pytest.raises(GranularGraphError, match=r"multi_source must be true or false"):
        from_spec({"network": {"builder": "focusing", "levels": 2, "multi_source": value}})
    with pytest.raises(GranularGraphError, match=r"leading_only must be true or false"):
        propagate(y_split(35.0), leading_only=value)


def test_a_real_flag_still_builds_what_it_says():
    sources = [n for n, k in focusing(2, multi_source=True).nodes(data="kind") if k == "source"]
    assert len(sources) == 3


def test_varying_amplitude_and_striker_velocity_together_is_refused():
    with pytest.raises(GranularGraphError, match="both amplitude and striker_velocity"):
        screen(BASE, {"amplitude": [1.0, 100.0], "striker_velocity": [0.44]})


def _local(res):
    return "big"


@pytest.mark.parametrize("kwargs, message", [
    ({"objective": 42}, "objective must be one of"),
    ({"executor": "processes:2"}, "executor must be a concurrent.futures.Executor"),
    ({"model": "dem", "dem_options": {"bogus": 1}}, r"dem_options.bogus: not a keyword of simulate\(\)"),
    ({"objective": _local}, r"returned 'big' \(str\) for the design \{'alpha_deg': 35.0\}"),
])
def test_screen_api_misuse_is_one_line(kwargs, message):
    with pytest.raises(GranularGraphError, match=message):
        screen(BASE, {"alpha_deg": [35.0]}, **kwargs)


def test_an_objective_a_process_pool_cannot_pickle_is_refused_before_running():
    with ProcessPoolExecutor(1) as pool:
        with pytest.raises(GranularGraphError, match="cannot be sent to the executor's workers"):
            screen(BASE, {"alpha_deg": [35.0]}, objective=lambda res: 1.0, executor=pool)


def test_ids_that_print_alike_are_refused():
    G = nx.DiGraph()
    G.add_node("s", kind="source", pos=(0.0, 0.0))
    add_chain(G, "s", 0.0, 3, "split", node="sp")
    add_chain(G, "sp", 0.7, 3, "exit", node=1)
    add_chain(G, "sp", -0.7, 3, "exit", node="1")
    with pytest.raises(GranularGraphError, match=r"nodes 1 and '1' print as one id '1'"):
        validate(G)


def test_a_long_straight_chain_is_not_refused_for_round_off_of_its_far_beads():
    # 2e6 beads reach 19 km from the origin, where one ulp of a coordinate exceeds 1e-9 of a bead
    G = chain(2_000_000)
    assert G.number_of_edges() == 1


def test_symbolic_forms_and_drawings_of_huge_scenes_are_refused_before_the_work():
    from granular_graph.plotting import plot_network
    from granular_graph.symbolic import exit_forms

    G = paper_network(30)
    with pytest.raises(GranularGraphError, match=r"exit_forms: the scene has 992 junctions"):
        exit_forms(G)
    H = paper_network(80)
    with pytest.raises(GranularGraphError, match=r"plot_network: the scene has [\d,]+ beads"):
        plot_network(H, propagate(H))


def test_validate_with_an_unwritable_docs_folder_is_one_line(capsys):
    from granular_graph.cli import main

    assert main(["validate", "--quick", "--case", "table1", "--docs", "/proc/x"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--docs /proc/x: cannot write there" in err and "Traceback" not in err


def test_pulses_beyond_the_hertz_range_are_flagged_by_the_pass_and_refused_by_the_dem():
    from granular_graph.dem import simulate
    from granular_graph.excitation import hertz_amplitude_limit
    from granular_graph.materials import DEFAULT_BEAD

    assert propagate(chain(10)).flags == ()
    (flag,) = propagate(chain(10), striker_velocity=1e6).flags
    assert flag.startswith("source 'source': an incident pulse of 2.094e+09 N is above 1.466e+04 N")
    assert propagate(chain(10), amplitude=0.99 * hertz_amplitude_limit(DEFAULT_BEAD)).flags == ()
    with pytest.raises(GranularGraphError, match="outside the DEM's range"):
        simulate(chain(10), striker_velocity=1e6)


def test_a_material_table_without_poisson_ratio_names_what_is_missing():
    spec = {"network": {"builder": "chain", "n_beads": 5},
            "bead": {"material": {"density": 7800.0, "youngs_modulus": 2e11}}}
    with pytest.raises(GranularGraphError, match=r"bead.material: give poisson_ratio too"):
        from_spec(spec)


def test_max_designs_must_be_a_positive_integer():
    with pytest.raises(GranularGraphError, match=r"screen: max_designs must be an integer >= 1, got -1"):
        screen(BASE, {"alpha_deg": [35.0]}, max_designs=-1)
