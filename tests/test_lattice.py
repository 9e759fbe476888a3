"""The lattice pass equals the graph pass on the paper network and reaches N = 2000."""

import math

import numpy as np
import pytest

from granular_graph import coefficients as coef
from granular_graph.lattice import paper_lattice_pass
from granular_graph.propagation import propagate
from granular_graph.topologies import paper_network


@pytest.mark.parametrize("alpha_deg", [30.0, 35.0, 41.0, 45.0])
@pytest.mark.parametrize("branch_beads", [6, 16])
def test_lattice_pass_is_the_graph_pass(alpha_deg, branch_beads):
    for n in range(1, 25):
        lat = paper_lattice_pass(n, alpha_deg, branch_beads, amplitude=10.0)
        graph = propagate(paper_network(n, alpha_deg, branch_beads), amplitude=10.0)
        for j, row in enumerate(graph.exits):
            assert lat.log_amplitude[j] == pytest.approx(row.log_amplitude, rel=1e-13, abs=1e-13)
            assert lat.time[j] == pytest.approx(row.time, rel=1e-13)
            assert tuple(lat.words[j]) == (row.path["S"], row.path["C"], row.path["M"])
            assert lat.r[j] == pytest.approx(row.r)


@pytest.mark.parametrize("amplitude", [1e-300, 1e-6, 1.0, 1e4])
def test_n_2000_stays_finite_and_equals_the_seeds_closed_form(amplitude):
    n, a = 2000, math.radians(35.0)
    lat = paper_lattice_pass(n, amplitude=amplitude)
    assert np.all(np.isfinite(lat.log_amplitude)) and np.all(np.isfinite(lat.time))
    r = np.abs(lat.r)
    closed = math.log(amplitude) + n * (coef.log_split(a) + (0.5 + r) * coef.log_corner(a)
                                        + (0.5 - r) * coef.log_recombine(a))
    np.testing.assert_allclose(lat.log_amplitude, closed, rtol=1e-12)
    np.testing.assert_array_equal(lat.log_amplitude, lat.log_amplitude[::-1])  # mirror exits
    assert lat.time[n // 2] == lat.time.min()  # the middle, least-attenuated pulse is fastest


def test_n_2000_scales_exactly_with_the_incident_amplitude():
    small, big = paper_lattice_pass(2000, amplitude=1e-6), paper_lattice_pass(2000, amplitude=1e4)
    np.testing.assert_allclose(big.log_amplitude - small.log_amplitude, math.log(1e10), rtol=1e-12)
    np.testing.assert_allclose(big.time / small.time, 1e10 ** (-1 / 6), rtol=1e-12)
