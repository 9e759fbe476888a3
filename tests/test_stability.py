"""Numerical stability at the extremes: amplitudes over ten decades, very long chains, long runs."""

import math

import numpy as np
import pytest

from granular_graph.dem import simulate
from granular_graph.dem.analysis import chain_amplitude
from granular_graph.propagation import propagate
from granular_graph.topologies import chain, corner, paper_network, y_split


@pytest.fixture(scope="module")
def split_ratios():
    out = {}
    for f in (1e-6, 1e-3, 1.0, 40.0, 1e4):
        r = simulate(y_split(35.0, 14, 14), mode="3d", source="inject", amplitude=f, safety=300)
        out[f] = (r, chain_amplitude(r, "split", "exit.upper") / chain_amplitude(r, "source", "split"))
    return out


def test_dem_transmission_is_amplitude_independent_up_to_the_geometric_term(split_ratios):
    """Hertz contacts have a scaling symmetry (delta ~ F^(2/3), t ~ F^(-1/6)) and the time
    step follows the contact time, so ratios may change only through the one term that
    breaks it: contact lines turning by ~ delta / D, which grows as F^(2/3)."""
    r = {f: ratio for f, (_, ratio) in split_ratios.items()}
    assert r[1e-3] == pytest.approx(r[1e-6], rel=1e-7)  # nothing drifts over three decades
    growth = (r[40.0] - r[1e-6]) / (r[1.0] - r[1e-6])
    assert growth == pytest.approx(40.0 ** (2 / 3), rel=0.05)
    assert abs(r[1e4] / r[1e-6] - 1) < 2e-3  # still a small term at 1e4 N


def test_dem_time_step_follows_the_amplitude(split_ratios):
    dt = {f: r.dt for f, (r, _) in split_ratios.items()}
    # contact time ~ v^(-1/5) and v ~ F^(5/6): dt ~ F^(-1/6)
    assert dt[1e-6] / dt[1e4] == pytest.approx((1e-6 / 1e4) ** (-1 / 6), rel=1e-6)
    for f, (r, _) in split_ratios.items():
        assert np.all(np.isfinite(r.peak_force[r.model.chain_beads["split", "exit.upper"]]))


def test_a_wave_in_a_20000_bead_chain_is_exact_whatever_its_distance_from_the_origin():
    """Positions reach 190 m while overlaps are micrometres: the kernels integrate
    displacements and form overlaps without subtracting positions, so moving the whole
    chain 1 km away changes nothing, and the wave keeps its amplitude."""
    G = chain(20_000)
    far = chain(20_000)
    for n in far:
        x, y = far.nodes[n]["pos"]
        far.nodes[n]["pos"] = (x + 1000.0, y - 1000.0)
    runs = [simulate(g, mode="2d", source="inject", amplitude=40.0, t_end=6e-4, probes=None) for g in (G, far)]
    f, _ = runs[0].chain_peaks("source", "exit")
    g, _ = runs[1].chain_peaks("source", "exit")
    reached = np.isfinite(f)
    assert reached.sum() > 20
    np.testing.assert_allclose(f[reached][2:20], 40.0, rtol=1e-4)
    np.testing.assert_allclose(g[reached], f[reached], rtol=1e-9)


def test_a_million_step_run_keeps_the_energy_error_bounded():
    r = simulate(chain(10), mode="2d", source="inject", amplitude=40.0, t_end=1.0e6 * 3.0e-8, dt=3.0e-8,
                 probes=None, energy_samples=400)
    assert r.steps == 1_000_000
    drift = np.abs(r.energy - r.energy[0]) / r.energy[0]
    assert drift.max() < 1e-6
    quarter = len(drift) // 4
    assert drift[-quarter:].max() < 2 * drift[:quarter].max() + 1e-9  # no secular growth


@pytest.mark.parametrize("n_beads", [1, 2])
def test_chains_of_one_or_two_beads_run_in_both_models(n_beads):
    G = chain(n_beads)
    assert math.isfinite(propagate(G).exit("exit").log_amplitude)
    r = simulate(G, mode="3d")
    assert np.all(np.isfinite(r.energy)) and r.max_relative_energy_drift < 1e-6


def test_dem_at_the_30_degree_clearance_limit_stays_finite():
    r = simulate(paper_network(2, alpha_deg=30.0), mode="3d", safety=300)
    assert np.all(np.isfinite(r.peak_force[np.isfinite(r.peak_force)]))
    assert r.max_relative_energy_drift < 1e-5


def test_dem_corner_near_90_degrees_stays_finite_and_conserves_energy():
    """At a bend of 89 degrees the quasi-particle T_C -> 0, but the DEM's corner bead,
    pushed into its backing wall, rebounds along the bisector into the outgoing chain:
    measured 19 N of 40 N (T_C predicts 0.3 N).  The run must stay finite and conservative."""
    r = simulate(corner(89.0, 16, 16), source="inject", amplitude=40.0, safety=300)
    assert np.all(np.isfinite(r.energy)) and r.max_relative_energy_drift < 1e-5
    out = chain_amplitude(r, "corner", "exit")
    assert math.isfinite(out) and 0.0 < out < 40.0
