"""The analytic pass: the seed's closed forms, extremes, and physical invariants on random networks."""

import math
import sys
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from granular_graph import coefficients as coef
from granular_graph.errors import ExcitationError, GranularGraphError, UnsupportedJunctionError
from granular_graph.materials import DEFAULT_BEAD
from granular_graph.propagation import compile_scene, propagate
from granular_graph.solitary import log_wave_speed, striker_amplitude, wave_speed
from granular_graph.topologies import chain, corner, paper_network, y_merge, y_split

sys.path.insert(0, str(Path(__file__).resolve().parent))
from strategies import diamonds, paper_networks, scenes, trees  # noqa: E402

D = DEFAULT_BEAD.diameter
PROPERTY = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])


def seed_log_f(n, r, alpha):
    """log of the seed's F(N, r)/F_i = [T_S T_C^(1/2+|r|) T_M^(1/2-|r|)]^N (symmetric in r)."""
    r = abs(r)
    return n * (coef.log_split(alpha) + (0.5 + r) * coef.log_corner(alpha) + (0.5 - r) * coef.log_recombine(alpha))


@pytest.mark.parametrize("alpha_deg", [30.0, 33.0, 35.0, 40.0, 45.0])
def test_paper_network_reproduces_the_seeds_F_of_N_and_r_at_every_exit(alpha_deg):
    alpha = math.radians(alpha_deg)
    for n in range(1, 41):
        res = propagate(paper_network(n, alpha_deg=alpha_deg), amplitude=1.0)
        assert len(res.exits) == n + 1
        for row in res.exits:
            assert row.log_amplitude == pytest.approx(seed_log_f(n, row.r, alpha), rel=1e-12, abs=1e-12)
            # ... and the path word is the seed's count: N splits, N(1/2+|r|) corners, N(1/2-|r|) merges.
            assert row.path == {"S": n, "C": round(n * (0.5 + abs(row.r))), "M": round(n * (0.5 - abs(row.r)))}


@pytest.mark.parametrize("n", [2, 4, 6, 8])
def test_middle_exit_is_reached_through_n_splits_n2_corners_n2_merges(n):
    res = propagate(paper_network(n))
    middle = res.exit(f"exit.{n // 2}")
    assert middle.r == 0.0 and middle.path == {"S": n, "C": n // 2, "M": n // 2}
    assert middle.amplitude == max(row.amplitude for row in res.exits)


@pytest.mark.parametrize("n", [1, 2, 5, 12, 40])
def test_mirror_exits_are_equal(n):
    res = propagate(paper_network(n, alpha_deg=37.0), leading_only=False)
    for j in range(n + 1):
        a, b = res.exit(f"exit.{j}"), res.exit(f"exit.{n - j}")
        assert a.log_amplitude == pytest.approx(b.log_amplitude, rel=1e-12)
        assert a.time == pytest.approx(b.time, rel=1e-12)


def test_n0_and_xi0_fitted_from_the_pass_equal_the_closed_forms():
    """Fit as the seed does: log F_middle against N (N = 1 excluded, odd N from the regression over r)."""
    alpha = math.radians(35.0)
    levels, log_middle, ys, log_rel = [], [], [], []
    for n in range(2, 9):
        res = propagate(paper_network(n, alpha_deg=35.0), amplitude=1.0)
        r = np.array([row.r for row in res.exits if row.r >= 0])
        lf = np.array([row.log_amplitude for row in res.exits if row.r >= 0])
        slope, intercept = np.polyfit(r, lf, 1)  # log F = log F_middle - N r / xi0
        levels.append(n)
        log_middle.append(intercept)
        ys.extend(n * r)
        log_rel.extend(lf - intercept)
    n0_fit = -1.0 / np.polyfit(levels, log_middle, 1)[0]
    xi0_fit = -1.0 / np.polyfit(ys, log_rel, 1)[0]
    assert n0_fit == pytest.approx(coef.n0(alpha), rel=1e-10)
    assert xi0_fit == pytest.approx(coef.xi0(alpha), rel=1e-10)
    assert round(n0_fit, 4) == 2.8815 and round(xi0_fit, 4) == 1.5568  # the seed prints 1.57: a slip


def test_n200_at_1e_minus_300_newton_stays_finite_and_equals_the_closed_form():
    alpha = math.radians(35.0)
    res = propagate(paper_network(200), amplitude=1e-300)
    for row in res.exits:
        assert math.isfinite(row.log_amplitude) and math.isfinite(row.time)
        assert row.log_amplitude == pytest.approx(math.log(1e-300) + seed_log_f(200, row.r, alpha), rel=1e-12)
    assert res.exit("exit.0").amplitude == 0.0  # underflows in linear space; the log does not


@pytest.mark.parametrize("bend_deg", [85.0, 89.0, 89.9, 89.99999])
def test_bends_near_90_degrees_give_finite_ordered_results(bend_deg):
    rows = [propagate(corner(b, 10, 10), amplitude=48.7).exit("exit") for b in (bend_deg - 1e-3, bend_deg)]
    assert all(math.isfinite(r.log_amplitude) and math.isfinite(r.time) for r in rows)
    assert rows[1].log_amplitude < rows[0].log_amplitude  # a sharper bend transmits less ...
    assert rows[1].time > rows[0].time  # ... and the weaker pulse is slower
    assert rows[1].log_amplitude == pytest.approx(math.log(48.7) + coef.log_corner(math.radians(bend_deg)), rel=1e-13)


def test_the_30_degree_clearance_limit_gives_finite_ordered_results():
    res = propagate(paper_network(6, alpha_deg=30.0))
    amp = [res.exit(f"exit.{j}").log_amplitude for j in range(4)]
    assert all(math.isfinite(a) for a in amp)
    assert amp[0] < amp[1] < amp[2] < amp[3]  # from the side to the middle


def test_a_chain_of_100000_beads_propagates_exactly_like_a_chain_of_10():
    short, long = propagate(chain(10), amplitude=48.7).exit("exit"), propagate(chain(100_000), amplitude=48.7).exit("exit")
    assert long.log_amplitude == short.log_amplitude
    assert long.time / short.time == pytest.approx(100_001 / 11, rel=1e-12)
    assert short.time == pytest.approx(11 * D / wave_speed(DEFAULT_BEAD, 48.7), rel=1e-13)


def test_default_excitation_is_the_seeds_striker_and_overrides_apply():
    G = y_split(35.0)
    assert propagate(G).incident["source"][0] == pytest.approx(striker_amplitude(DEFAULT_BEAD, 0.44))
    assert propagate(G, striker_velocity=0.88).incident["source"][0] == pytest.approx(
        striker_amplitude(DEFAULT_BEAD, 0.88))
    G.nodes["source"]["amplitude"] = 30.0
    assert propagate(G).incident["source"][0] == 30.0
    assert propagate(G, amplitude=5.0).incident["source"][0] == 5.0


@pytest.mark.parametrize("kwargs", [{"amplitude": 0.0}, {"amplitude": -1.0}, {"striker_velocity": -0.1},
                                    {"amplitude": 1.0, "striker_velocity": 1.0}])
def test_bad_excitation_is_refused(kwargs):
    with pytest.raises(ExcitationError):
        propagate(chain(3), **kwargs)


@pytest.mark.parametrize("kwargs", [{"merge_window": -1.0}, {"prune_rtol": math.nan}, {"max_pulses": 0}])
def test_bad_tolerances_are_refused(kwargs):
    with pytest.raises(GranularGraphError, match=next(iter(kwargs))):
        propagate(chain(3), **kwargs)


def test_y_merge_of_two_equal_synchronised_sources_recombines():
    res = propagate(y_merge(35.0, 10, 10), amplitude=20.0)
    row = res.exit("exit")
    assert row.path == {"S": 0, "C": 0, "M": 1}
    assert row.amplitude == pytest.approx(20.0 * coef.recombine(math.radians(35.0)), rel=1e-13)


def test_late_source_falls_back_to_a_corner_and_trails():
    G = y_merge(35.0, 10, 10)
    late = G.nodes["source.lower"]
    res_early = propagate(G, amplitude=20.0)
    late["time"] = 1e-3  # far outside the coincidence window
    res = propagate(G, amplitude=20.0, leading_only=False)
    pulses = res.chains["merge", "exit"]
    assert len(pulses) == 2 and pulses[1].t_start - pulses[0].t_start == pytest.approx(1e-3, rel=1e-9)
    for p in pulses:
        assert p.log_amplitude == pytest.approx(math.log(20.0) + coef.log_corner(math.radians(35.0)), rel=1e-13)
    assert res.exit("exit").amplitude < res_early.exit("exit").amplitude


def test_coincidence_window_is_tied_to_the_pulse_duration():
    from granular_graph.solitary import pulse_duration

    G = y_merge(35.0, 10, 10)
    tau = pulse_duration(DEFAULT_BEAD, 20.0)
    G.nodes["source.lower"]["time"] = 0.05 * tau
    assert propagate(G, amplitude=20.0, merge_window=0.1).exit("exit").path["M"] == 1
    assert propagate(G, amplitude=20.0, merge_window=0.01).exit("exit").path["M"] == 0


def test_unequal_amplitudes_beyond_the_tolerance_fall_back():
    G = y_merge(35.0, 10, 10)
    G.nodes["source.upper"]["amplitude"] = 20.0
    G.nodes["source.lower"]["amplitude"] = 20.0 * (1 + 1e-3)
    row = propagate(G).exit("exit")
    assert row.path["M"] == 0
    assert row.amplitude == pytest.approx(20.0 * (1 + 1e-3) * coef.corner(math.radians(35.0)), rel=1e-12)
    assert propagate(G, amplitude_rtol=1e-2).exit("exit").path["M"] == 1


def test_asymmetric_split_is_refused_naming_the_node():
    G = y_split(35.0)
    x, y = G.nodes["split"]["pos"]
    a = math.radians(50.0)
    G.nodes["exit.upper"]["pos"] = (x + 11 * D * math.cos(a), y + 11 * D * math.sin(a))
    with pytest.raises(UnsupportedJunctionError, match=r"split 'split' has 2 branches at 50, 35 degrees"):
        propagate(G)


def test_trailing_trains_are_pruned_and_counted():
    G = paper_network(12, branch_beads=16)
    full = propagate(G, leading_only=False, prune_rtol=0.0, max_pulses=10_000)
    pruned = propagate(G, leading_only=False, prune_rtol=0.1)
    assert pruned.n_pulses < full.n_pulses and pruned.dropped["below_prune_rtol"] > 0
    for e, pulses in pruned.chains.items():
        biggest = max(p.log_amplitude for p in pulses)
        assert all(p.log_amplitude >= biggest + math.log(0.1) - 1e-12 for p in pulses)
        # leading pulses are not changed by carrying trains
        assert pulses[0].log_amplitude == propagate(G).chains[e][0].log_amplitude
    capped = propagate(G, leading_only=False, max_pulses=3)
    assert max(len(p) for p in capped.chains.values()) <= 3


def test_compiled_scene_gives_the_same_result():
    G = paper_network(5)
    assert propagate(compile_scene(G)).exits == propagate(G).exits


# --- properties on random valid networks -------------------------------------------------------


@PROPERTY
@given(scenes, st.floats(1e-3, 1e3))
def test_amplitudes_are_positive_and_finite(G, f):
    res = propagate(G, amplitude=f, leading_only=False)
    for pulses in res.chains.values():
        assert pulses and all(math.isfinite(p.log_amplitude) and p.amplitude > 0 for p in pulses)


@PROPERTY
@given(scenes, st.booleans())
def test_arrival_times_grow_along_every_path(G, leading_only):
    res = propagate(G, leading_only=leading_only)
    for (u, v), pulses in res.chains.items():
        assert all(p.t_end > p.t_start for p in pulses)
        assert [p.t_start for p in pulses] == sorted(p.t_start for p in pulses)
        for w in G.successors(v):  # leaving v no earlier than the first arrival at v
            first_in = min(res.chains[x, v][0].t_end for x in G.predecessors(v))
            assert res.chains[v, w][0].t_start >= first_in
    for row in res.exits:
        assert row.time > 0


@PROPERTY
@given(scenes, st.floats(1e-3, 1e2), st.floats(1e-2, 1e2))
def test_scaling_the_incident_amplitude_by_k_scales_amplitudes_by_k_and_times_by_k_to_minus_one_sixth(G, f, k):
    a = propagate(G, amplitude=f, leading_only=False)
    b = propagate(G, amplitude=k * f, leading_only=False)
    for e in a.chains:
        assert len(a.chains[e]) == len(b.chains[e])
        for p, q in zip(a.chains[e], b.chains[e]):
            assert q.log_amplitude == pytest.approx(p.log_amplitude + math.log(k), rel=1e-12, abs=1e-12)
            assert q.t_end == pytest.approx(p.t_end * k ** (-1 / 6), rel=1e-11)


@PROPERTY
@given(diamonds(equal=True), st.floats(1.0, 100.0))
def test_a_merge_fed_two_identical_branches_gives_t_m(diamond, f):
    G, alpha, gamma = diamond
    res = propagate(G, amplitude=f)
    (merge,) = [n for n, k in G.nodes(data="kind") if k == "merge"]
    ins = [res.leading(p, merge) for p in G.predecessors(merge)]
    assert ins[0].log_amplitude == ins[1].log_amplitude and ins[0].t_end == ins[1].t_end
    out = res.leading(merge, next(iter(G.successors(merge))))
    assert out.log_amplitude == pytest.approx(ins[0].log_amplitude + coef.log_recombine(gamma), rel=1e-13, abs=1e-13)
    assert out.word[2] == 1


@PROPERTY
@given(diamonds(equal=False), st.floats(1.0, 100.0))
def test_a_merge_fed_unequal_branches_gives_the_corner_fallback(diamond, f):
    G, alpha, gamma = diamond
    res = propagate(G, amplitude=f, leading_only=False)
    (merge,) = [n for n, k in G.nodes(data="kind") if k == "merge"]
    ins = sorted((res.leading(p, merge) for p in G.predecessors(merge)), key=lambda p: p.t_end)
    assert ins[0].log_amplitude > ins[1].log_amplitude  # the larger pulse is faster and leads
    out = res.chains[merge, next(iter(G.successors(merge)))]
    assert out[0].log_amplitude == pytest.approx(ins[0].log_amplitude + coef.log_corner(gamma), rel=1e-13, abs=1e-13)
    assert out[0].word[2] == 0 and out[0].t_start == ins[0].t_end
    # unless pruned, the later pulse follows as a trailing pulse through its own corner
    if ins[1].log_amplitude >= ins[0].log_amplitude + math.log(1e-3):
        assert len(out) == 2
        assert out[1].log_amplitude == pytest.approx(ins[1].log_amplitude + coef.log_corner(gamma), rel=1e-13, abs=1e-13)


@PROPERTY
@given(trees())
def test_a_tree_transmits_the_product_of_its_coefficients(G):
    res = propagate(G, amplitude=1.0)
    for row in res.exits:
        path = nx.shortest_path(G, next(iter(res.incident)), row.node)
        expected = 0.0
        for a, n, b in zip(path, path[1:], path[2:]):
            from granular_graph.network import junction_angles

            angle = junction_angles(G, n)[n, b]
            expected += coef.log_split(angle) if G.nodes[n]["kind"] == "split" else coef.log_corner(angle)
        assert row.log_amplitude == pytest.approx(expected, abs=1e-12)
        # and arrives after the sum of its chains' travel times
        t = 0.0
        lf = 0.0
        for a, n in zip(path, path[1:]):
            t += math.hypot(*np.subtract(G.nodes[n]["pos"], G.nodes[a]["pos"])) / math.exp(
                log_wave_speed(DEFAULT_BEAD, lf))
            if n != row.node:
                angle = junction_angles(G, n)[n, path[path.index(n) + 1]]
                lf += coef.log_split(angle) if G.nodes[n]["kind"] == "split" else coef.log_corner(angle)
        assert row.time == pytest.approx(t, rel=1e-12)
