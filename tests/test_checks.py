"""The input-validation layer (granular_graph/checks.py) at every entry point it guards.

A table of hostile values per entry point -- Material, Bead, validate, the builders, propagate's
tolerances and excitation -- each refused with one line naming the key and the valid range; and
hypothesis tests that any float, int, bool, str or None fed to a numeric field either builds a
valid object (whose analytic result holds no NaN) or raises a GranularGraphError, never a
TypeError, a bare ValueError, an OverflowError or a ZeroDivisionError.
"""

from __future__ import annotations

import math
import tomllib

import networkx as nx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from granular_graph import checks
from granular_graph.errors import (
    ChainLengthError,
    ExcitationError,
    GranularGraphError,
    MaterialError,
    PositionError,
    SceneError,
)
from granular_graph.materials import STEEL_420C, Bead, Material
from granular_graph.network import validate
from granular_graph.propagation import propagate
from granular_graph.scenefile import from_spec
from granular_graph.topologies import chain, honeycomb, paper_network, y_split

STEEL = {"density": 7800.0, "youngs_modulus": 200e9, "poisson_ratio": 0.28}
RHO = "density must be a finite number in [1, 1e5] (kg/m^3), got"
E = "youngs_modulus must be a finite number in [1e3, 1e13] (Pa), got"
NU = "poisson_ratio must be a finite number in (-1, 0.5), got"
D = "diameter must be a finite number in [1e-6, 10] (m), got"


def refused(call, error=GranularGraphError) -> str:
    """The message of the one-line error ``call()`` raises."""
    with pytest.raises(error) as info:
        call()
    message = str(info.value)
    assert "\n" not in message and message
    return message


def material(**kw):
    return Material("m", **{**STEEL, **kw})


MATERIAL_CASES = [
    ({"density": True}, f"material 'm': {RHO} True (bool)"),
    ({"density": "7800"}, f"material 'm': {RHO} '7800' (str)"),
    ({"density": None}, f"material 'm': {RHO} None (NoneType)"),
    ({"density": [7800.0]}, f"material 'm': {RHO} [7800.0] (list)"),
    ({"density": math.nan}, f"material 'm': {RHO} nan"),
    ({"density": -1.0}, f"material 'm': {RHO} -1.0"),
    ({"density": 0.5}, f"material 'm': {RHO} 0.5"),
    ({"density": 1e6}, f"material 'm': {RHO} 1000000.0"),
    ({"density": 10**400}, f"material 'm': {RHO} 1000000"),
    ({"youngs_modulus": 1e308}, f"material 'm': {E} 1e+308"),
    ({"youngs_modulus": 1e-320}, f"material 'm': {E} 1e-320"),
    ({"youngs_modulus": math.inf}, f"material 'm': {E} inf"),
    ({"youngs_modulus": "200e9"}, f"material 'm': {E} '200e9' (str)"),
    ({"youngs_modulus": 999.0}, f"material 'm': {E} 999.0"),
    ({"poisson_ratio": 0.5}, f"material 'm': {NU} 0.5"),
    ({"poisson_ratio": -1}, f"material 'm': {NU} -1"),
    ({"poisson_ratio": "0.3"}, f"material 'm': {NU} '0.3' (str)"),
    ({"poisson_ratio": False}, f"material 'm': {NU} False (bool)"),
]


@pytest.mark.parametrize("kwargs, message", MATERIAL_CASES)
def test_hostile_material_values_are_refused_in_one_line(kwargs, message):
    assert refused(lambda: material(**kwargs), MaterialError).startswith(message)


def test_material_name_and_source_must_be_strings():
    assert refused(lambda: Material(["steel"], **STEEL), MaterialError) == \
        "material: name must be a string, got ['steel'] (list)"
    assert refused(lambda: Material("m", **STEEL, source=3), MaterialError) == \
        "material 'm': source must be a string, got 3 (int)"


@pytest.mark.parametrize("value, got", [
    (True, "True (bool)"), (1e300, "1e+300"), (0.0, "0.0"), (-0.0095, "-0.0095"), (11.0, "11.0"),
    (1e-7, "1e-07"), ("0.0095", "'0.0095' (str)"), (None, "None (NoneType)"), (math.nan, "nan"),
])
def test_hostile_bead_diameters_are_refused_in_one_line(value, got):
    assert refused(lambda: Bead(STEEL_420C, value), MaterialError) == f"bead of steel_420c: {D} {got}"


def test_the_range_ends_are_valid_and_give_finite_results():
    for rho in (1.0, 1e5):
        for e in (1e3, 1e13):
            for nu in (math.nextafter(-1.0, 0.0), math.nextafter(0.5, 0.0)):
                for d in (1e-6, 10.0):
                    res = propagate(y_split(35.0, bead=Bead(Material("m", rho, e, nu), d)))
                    assert all(math.isfinite(row.amplitude) and row.amplitude > 0 and math.isfinite(row.time)
                               for row in res.exits)


def test_scene_file_values_of_the_wrong_type_are_refused():
    """The issue's TOML cases: ``diameter = true`` was a 1 m bead, ``density = "7800"`` a string."""
    def scene(bead: str):
        return from_spec(tomllib.loads('[network]\nbuilder = "chain"\n[bead]\n' + bead))

    assert D + " True (bool)" in refused(lambda: scene("diameter = true"), SceneError)
    assert D + " 1e+300" in refused(lambda: scene("diameter = 1e300"), SceneError)
    text = 'material = {density = "7800", youngs_modulus = 2e11, poisson_ratio = 0.28}'
    assert RHO + " '7800' (str)" in refused(lambda: scene(text), SceneError)
    for e, got in (("1e308", "1e+308"), ("1e-320", "1e-320")):
        text = f"material = {{density = 7800.0, youngs_modulus = {e}, poisson_ratio = 0.28}}"
        assert f"{E} {got}" in refused(lambda: scene(text), SceneError)


def _moved(pos):
    G = chain(3)
    G.nodes["exit"]["pos"] = pos
    return G


POS = "give two finite numbers (x, y) in metres, each in [-1e9, 1e9]"


@pytest.mark.parametrize("G, error, message", [
    (_moved((1e308, 0.0)), PositionError, f"node 'exit' has pos=(1e+308, 0.0); {POS}"),
    (_moved((-1e308, 0.0)), PositionError, f"node 'exit' has pos=(-1e+308, 0.0); {POS}"),
    (_moved((0.0, 2e9)), PositionError, f"node 'exit' has pos=(0.0, 2000000000.0); {POS}"),
    (_moved((True, 0.0)), PositionError, f"node 'exit' has pos=(True, 0.0); {POS}"),
    (_moved(("0.038", 0.0)), PositionError, f"node 'exit' has pos=('0.038', 0.0); {POS}"),
    (nx.relabel_nodes(chain(3), {"exit": ("e", 1)}), GranularGraphError,
     "node id must be a string (or an integer), got ('e', 1) (tuple)"),
    (nx.relabel_nodes(chain(3), {"exit": 1.0}), GranularGraphError,
     "node id must be a string (or an integer), got 1.0 (float)"),
    (nx.relabel_nodes(chain(3), {"exit": frozenset("e")}), GranularGraphError,
     "node id must be a string (or an integer), got frozenset({'e'}) (frozenset)"),
])
def test_hostile_scene_values_are_refused_by_validate(G, error, message):
    assert refused(lambda: validate(G), error) == message


@pytest.mark.parametrize("key, value, message", [
    ("r", math.nan, "exit 'exit': r must be a finite number, got nan"),
    ("r", "0.5", "exit 'exit': r must be a finite number, got '0.5' (str)"),
])
def test_exit_r_must_be_a_finite_number(key, value, message):
    G = chain(3)
    G.nodes["exit"][key] = value
    assert refused(lambda: validate(G)) == message


def test_a_chain_of_more_than_ten_million_beads_is_refused_before_it_is_allocated():
    G = chain(3)
    G.edges["source", "exit"]["n_beads"] = 10**30
    assert "give an integer in [0, 10,000,000]" in refused(lambda: validate(G), ChainLengthError)


@pytest.mark.parametrize("value, got", [
    (math.nan, "nan"), (math.inf, "inf"), (0.0, "0.0"), (-1e-6, "-1e-06"), (0.2, "0.2"),
    (True, "True (bool)"), ("1e-6", "'1e-6' (str)"), (None, "None (NoneType)"),
])
def test_length_rtol_must_be_a_finite_fraction_up_to_a_tenth(value, got):
    assert refused(lambda: validate(chain(3), length_rtol=value)) == \
        f"validate: length_rtol must be a finite number in (0, 0.1], got {got}"


def test_length_rtol_in_range_keeps_the_closure_check():
    G = _moved((4 * 0.0095 * (1 + 1e-3), 0.0))
    assert validate(G, length_rtol=0.01) is G
    assert "does not close" in refused(lambda: validate(G, length_rtol=1e-6))


ALPHA = "alpha_deg must be a finite number in (0, 90) (degrees), got"


@pytest.mark.parametrize("build, message", [
    (lambda: y_split(0), f"{ALPHA} 0"),
    (lambda: y_split(90.0), f"{ALPHA} 90.0"),
    (lambda: y_split(True), f"{ALPHA} True (bool)"),
    (lambda: y_split("35"), f"{ALPHA} '35' (str)"),
    (lambda: y_split(math.nan), f"{ALPHA} nan"),
    (lambda: paper_network(4, alpha_deg=None), f"{ALPHA} None (NoneType)"),
    (lambda: paper_network(0), "levels must be an integer >= 1, got 0"),
    (lambda: paper_network(True), "levels must be an integer >= 1, got True (bool)"),
    (lambda: paper_network(2.0), "levels must be an integer >= 1, got 2.0 (float)"),
    (lambda: paper_network("2"), "levels must be an integer >= 1, got '2' (str)"),
    (lambda: chain(-1), "n_beads must be an integer >= 0, got -1"),
    (lambda: chain(1.5), "n_beads must be an integer >= 0, got 1.5 (float)"),
    (lambda: honeycomb(2, None), "cols must be an integer >= 1, got None (NoneType)"),
])
def test_hostile_builder_arguments_are_refused_in_one_line(build, message):
    assert refused(build) == message


G2 = paper_network(2)


@pytest.mark.parametrize("kwargs, message", [
    ({"prune_rtol": 2, "leading_only": False}, "propagate: prune_rtol must be a finite number in [0, 1), got 2"),
    ({"prune_rtol": 1.0}, "propagate: prune_rtol must be a finite number in [0, 1), got 1.0"),
    ({"prune_rtol": "0.001"}, "propagate: prune_rtol must be a finite number in [0, 1), got '0.001' (str)"),
    ({"amplitude_rtol": math.nan}, "propagate: amplitude_rtol must be a finite number >= 0, got nan"),
    ({"amplitude_rtol": -1}, "propagate: amplitude_rtol must be a finite number >= 0, got -1"),
    ({"merge_window": math.inf}, "propagate: merge_window must be a finite number >= 0, got inf"),
    ({"merge_window": True}, "propagate: merge_window must be a finite number >= 0, got True (bool)"),
    ({"max_pulses": 0}, "propagate: max_pulses must be an integer >= 1, got 0"),
    ({"max_pulses": 64.0}, "propagate: max_pulses must be an integer >= 1, got 64.0 (float)"),
    ({"max_pulses": True}, "propagate: max_pulses must be an integer >= 1, got True (bool)"),
    ({"amplitude": 0.0}, "propagate: amplitude must be a finite number > 0 (N), got 0.0"),
    ({"amplitude": "48.7"}, "propagate: amplitude must be a finite number > 0 (N), got '48.7' (str)"),
    ({"striker_velocity": 1e-300},
     "propagate: striker_velocity must be a finite number in [1e-100, 1e100] (m/s), got 1e-300"),
    ({"striker_velocity": 1e300},
     "propagate: striker_velocity must be a finite number in [1e-100, 1e100] (m/s), got 1e+300"),
    ({"striker_velocity": True},
     "propagate: striker_velocity must be a finite number in [1e-100, 1e100] (m/s), got True (bool)"),
])
def test_hostile_propagate_arguments_are_refused_in_one_line(kwargs, message):
    assert refused(lambda: propagate(G2, **kwargs)) == message


def test_source_values_in_a_graph_go_through_the_same_layer():
    G = chain(3)
    G.nodes["source"]["time"] = "0"
    assert refused(lambda: validate(G), ExcitationError) == \
        "source 'source': time must be a finite number >= 0 (s), got '0' (str)"


def test_the_layer_converts_valid_values_exactly():
    assert checks.finite_number("", "x", 7800) == 7800.0 and type(checks.finite_number("", "x", 7800)) is float
    assert checks.integer("", "n", 12) == 12
    assert material(density=7800).density == 7800.0 == STEEL_420C.density
    assert checks.describe_range(1.0, 1e5) == "in [1, 1e5]" and checks.describe_range(high=0.1) == "<= 0.1"


# --- hypothesis: anything fed to a numeric field builds a valid object or raises one GranularGraphError ---

ANYTHING = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-10**4, max_value=10**4),
    st.sampled_from([10**30, -10**30, 2**63, 10**400]),
    st.booleans(),
    st.text(max_size=6),
    st.none(),
)
FAST = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _finite_result(res) -> None:
    for row in res.exits:
        assert math.isfinite(row.log_amplitude) and math.isfinite(row.time) and not math.isnan(row.amplitude)


def _outcome(call):
    """``call()``'s value, or None if it raised a GranularGraphError (anything else fails the test)."""
    try:
        return call()
    except GranularGraphError as exc:
        assert "\n" not in str(exc)
        return None


@FAST
@given(key=st.sampled_from(["density", "youngs_modulus", "poisson_ratio"]), value=ANYTHING)
def test_any_material_value_builds_a_valid_material_or_is_refused(key, value):
    m = _outcome(lambda: material(**{key: value}))
    if m is not None:
        assert all(math.isfinite(x) for x in (m.density, m.youngs_modulus, m.poisson_ratio, m.compliance))
        _finite_result(propagate(chain(4, bead=Bead(m, 0.0095))))


@FAST
@given(value=ANYTHING)
def test_any_diameter_builds_a_valid_bead_or_is_refused(value):
    b = _outcome(lambda: Bead(STEEL_420C, value))
    if b is not None:
        assert math.isfinite(b.mass) and b.mass > 0
        _finite_result(propagate(chain(4, bead=b)))


@FAST
@given(which=st.sampled_from(["x", "y", "r", "time", "amplitude", "striker_velocity", "length_rtol", "n_beads"]),
       value=ANYTHING)
def test_any_scene_value_validates_or_is_refused(which, value):
    G = chain(3)
    rtol = 1e-6
    if which in ("x", "y"):
        x, y = G.nodes["exit"]["pos"]
        G.nodes["exit"]["pos"] = (value, y) if which == "x" else (x, value)
    elif which == "r":
        G.nodes["exit"]["r"] = value
    elif which in ("time", "amplitude", "striker_velocity"):
        G.nodes["source"][which] = value
    elif which == "n_beads":
        G.edges["source", "exit"]["n_beads"] = value
    else:
        rtol = value
    if _outcome(lambda: validate(G, length_rtol=rtol)) is not None:
        _finite_result(propagate(G))


@FAST
@given(which=st.sampled_from(["alpha_deg", "levels", "branch_beads", "entry_beads", "exit_beads", "link_beads"]),
       value=ANYTHING)
def test_any_builder_argument_builds_a_valid_scene_or_is_refused(which, value):
    if which != "alpha_deg" and checks.is_integer(value) and value > 6:
        value = 6 if which == "levels" else value % 40  # valid but large: keep the test fast
    G = _outcome(lambda: paper_network(**{"levels": 2, which: value}))
    if G is not None:
        _finite_result(propagate(G))


@FAST
@given(which=st.sampled_from(["amplitude_rtol", "merge_window", "prune_rtol", "max_pulses", "amplitude",
                              "striker_velocity"]), value=ANYTHING, leading_only=st.booleans())
def test_any_propagate_argument_runs_or_is_refused(which, value, leading_only):
    res = _outcome(lambda: propagate(G2, leading_only=leading_only, **{which: value}))
    if res is not None:
        _finite_result(res)


@FAST
@given(node=st.one_of(st.text(max_size=4), st.integers(), st.floats(), st.booleans(),
                      st.tuples(st.integers(), st.integers()), st.frozensets(st.integers(), max_size=2)))
def test_any_node_id_validates_or_is_refused(node):
    G = chain(3)
    if node in G:
        return
    G = nx.relabel_nodes(G, {"exit": node})
    if _outcome(lambda: validate(G)) is not None:
        assert isinstance(node, (str, int)) and not isinstance(node, bool)
        assert [row.node for row in propagate(G).exits] == [node]


def test_a_source_time_of_none_is_refused_and_an_amplitude_of_none_means_not_set():
    G = chain(3)
    G.nodes["source"]["time"] = None
    assert refused(lambda: validate(G), ExcitationError) == \
        "source 'source': time is None; give a number of seconds >= 0 or leave the key out"
    G = chain(3)
    G.nodes["source"]["amplitude"] = None
    assert propagate(G).exits == propagate(chain(3)).exits
