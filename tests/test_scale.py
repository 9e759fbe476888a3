"""The path from a graph to a DEM model scales linearly with the beads (issue "DEM at scale").

The model of a honeycomb is pinned by what it must be, not by a stored copy: every chain's bead
count and the positions of its beads on its chain's line, and the contact count (the beads of every
chain, plus one per chain, plus the striker's). The costs are compared between two sizes, four times
apart, with generous bounds (process time; linear is 4x, quadratic 16x).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from granular_graph.dem import build_model, simulate
from granular_graph.network import validate
from granular_graph.topologies import honeycomb


def _wide(rows: int):
    """A wide, shallow honeycomb struck on its whole left side: 8 columns, ``rows`` rows."""
    return honeycomb(rows, 8, excite="all")


def _cost(f, repeat: int = 3) -> float:
    best = np.inf
    for _ in range(repeat):
        t = time.process_time()
        f()
        best = min(best, time.process_time() - t)
    return best


@pytest.mark.parametrize("mode", ["2d", "3d"])
def test_honeycomb_model_puts_every_chain_bead_on_its_chain_line(mode):
    G = _wide(9)
    m = build_model(G, mode=mode)
    d = G.graph["bead"].diameter
    assert set(m.chain_beads) == set(G.edges)
    for (u, v), idx in m.chain_beads.items():
        assert len(idx) == G.edges[u, v]["n_beads"]
        pu, pv = np.array(G.nodes[u]["pos"]), np.array(G.nodes[v]["pos"])
        t = (pv - pu) / np.linalg.norm(pv - pu)
        offset = m.pos[idx, :2] - pu
        along = offset @ t
        np.testing.assert_allclose(along, (np.arange(len(idx)) + 1.0) * d, rtol=1e-12)  # touching, from u on
        np.testing.assert_allclose(offset - along[:, None] * t, 0.0, atol=1e-15)  # on the line
        assert [m.labels[i] for i in idx] == [("chain", (u, v), k) for k in range(len(idx))]
    for n, i in m.node_bead.items():
        assert m.labels[i] == ("node", n) and tuple(m.pos[i, :2]) == tuple(map(float, G.nodes[n]["pos"]))
    n_chain_beads = sum(n for _, _, n in G.edges(data="n_beads"))
    n_sources = sum(k == "source" for _, k in G.nodes(data="kind"))
    assert m.n_beads == G.number_of_nodes() + n_chain_beads + n_sources  # one striker a source
    # neighbours along each chain (n_beads + 1 a chain) and each striker on its source; the
    # honeycomb's branches meet at 70 degrees, so no other pair starts within the contact gap
    assert len(m.contact_i) == n_chain_beads + G.number_of_edges() + n_sources
    assert np.all(m.contact_touch) and np.all(m.contact_i < m.contact_j)
    key = m.contact_i * m.n_beads + m.contact_j
    assert np.all(np.diff(key) > 0)  # sorted, each pair once


def test_honeycomb_kernel_arrays_keep_their_dtypes():
    u, vel, law, contacts, walls, channels = build_model(_wide(3), mode="2d").kernel_arrays()
    assert u.shape[1] == vel.shape[1] == contacts.sep.shape[1] == 2
    assert contacts.i.dtype == contacts.j.dtype == walls.bead.dtype == np.int64
    for a in (u, vel, contacts.k, contacts.r, contacts.sep, contacts.c0, contacts.g, channels.lateral,
              channels.k, channels.g):
        assert a.dtype == np.float64 and a.flags.c_contiguous


def test_build_model_cost_is_linear_in_the_beads():
    small, large = _wide(25), _wide(100)  # ~4,300 and ~17,500 beads
    build_model(small, mode="2d")
    ratio = _cost(lambda: build_model(large, mode="2d")) / _cost(lambda: build_model(small, mode="2d"))
    assert ratio < 8.0, f"build_model took {ratio:.1f}x as long for 4x the beads"


def test_validate_cost_is_linear_in_the_beads():
    small, large = _wide(25), _wide(100)
    ratio = _cost(lambda: validate(large)) / _cost(lambda: validate(small))
    assert ratio < 8.0, f"validate took {ratio:.1f}x as long for 4x the beads"


def test_dem_estimate_sums_each_sources_energy_once_not_once_a_bead(monkeypatch):
    # every left terminal is a source; the estimate's energy ceiling once summed, for every bead, the
    # energies of all its upstream sources (beads x sources calls): now one call a source
    import granular_graph.dem.simulate as _  # noqa: F401  (the module, not the function of that name)
    import sys

    module = sys.modules["granular_graph.dem.simulate"]
    calls = {"energy": 0, "amplitude_from_energy": 0}
    for name in calls:
        real = getattr(module, name)

        def counted(*args, _real=real, _name=name):
            calls[_name] += 1
            return _real(*args)

        monkeypatch.setattr(module, name, counted)
    G = _wide(25)
    n_sources = sum(k == "source" for _, k in G.nodes(data="kind"))
    n_exits = sum(k == "exit" for _, k in G.nodes(data="kind"))
    simulate(G, mode="2d", t_end=1e-8, energy_samples=1, max_bead_steps=None)
    assert calls["energy"] == n_sources
    assert calls["amplitude_from_energy"] <= n_exits  # the strongest pulse is at the exits (one bead kind)


def test_dem_setup_cost_is_linear_in_the_beads_and_sources():
    small, large = _wide(25), _wide(100)
    run = lambda G: simulate(G, mode="2d", t_end=1e-8, energy_samples=1, max_bead_steps=None)  # noqa: E731
    run(small)
    ratio = _cost(lambda: run(large), repeat=2) / _cost(lambda: run(small), repeat=2)
    assert ratio < 8.0, f"simulate's setup took {ratio:.1f}x as long for 4x the beads and sources"
