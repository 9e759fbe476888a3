"""Figures: beads drawn to scale where the geometry puts them, coloured by leading amplitude."""

import math

import numpy as np
import pytest

from granular_graph.materials import DEFAULT_BEAD
from granular_graph.plotting import bead_centres, plot_network
from granular_graph.propagation import propagate
from granular_graph.topologies import corner, paper_network


def test_every_bead_is_drawn_once_and_neighbours_touch():
    G = corner(40.0, 4, 6)
    beads = bead_centres(G)
    assert len(beads) == 3 + 4 + 6
    chain_beads = [(x, y) for what, owner, x, y, r in beads if owner == ("corner", "exit")]
    gaps = np.hypot(*np.diff(np.array(chain_beads), axis=0).T)
    np.testing.assert_allclose(gaps, DEFAULT_BEAD.diameter, rtol=1e-12)


def test_plot_colours_follow_the_leading_amplitudes():
    G = paper_network(3)
    res = propagate(G)
    fig = plot_network(G, res)
    coll = fig.axes[0].collections[0]
    values = np.asarray(coll.get_array())
    assert len(values) == len(bead_centres(G))
    logs = [p[0].log_amplitude / math.log(10) for p in res.chains.values()]
    assert values.max() == pytest.approx(math.log10(res.incident["source"][0]))
    assert values.min() == pytest.approx(min(logs))
    labels = [t.get_text() for t in fig.axes[0].texts]
    assert len(labels) == 4 and labels[0].startswith("exit.0")


def test_plot_handles_amplitudes_that_underflow():
    G = paper_network(40)
    fig = plot_network(G, propagate(G, amplitude=1e-300))
    assert np.all(np.isfinite(np.asarray(fig.axes[0].collections[0].get_array())))
