"""The batched leading pass is the scalar pass, design by design."""

import numpy as np
import pytest

from granular_graph.batch import propagate_batch, stack
from granular_graph.errors import GranularGraphError
from granular_graph.materials import DEFAULT_BEAD
from granular_graph.propagation import compile_scene, propagate
from granular_graph.solitary import pulse_duration
from granular_graph.topologies import focusing, honeycomb, paper_network, y_merge, y_split


def assert_same_as_scalar(graphs, amplitude=None):
    res = propagate_batch(stack([compile_scene(G) for G in graphs]), amplitude=amplitude)
    for k, G in enumerate(graphs):
        a = None if amplitude is None else float(np.broadcast_to(amplitude, (len(graphs),))[k])
        scalar = propagate(G, amplitude=a)
        for x, row in enumerate(scalar.exits):
            assert res.exit_names[x] == row.node
            assert res.log_amplitude[k, x] == row.log_amplitude  # the same arithmetic, bit for bit
            assert res.time[k, x] == pytest.approx(row.time, rel=1e-15)
            assert tuple(res.words[k, x]) == (row.path["S"], row.path["C"], row.path["M"])
    return res


def test_batched_paper_networks_equal_the_scalar_pass():
    assert_same_as_scalar([paper_network(5, alpha_deg=a, branch_beads=n) for a in (30.0, 37.0, 45.0)
                           for n in (4, 16)], amplitude=np.linspace(1.0, 60.0, 6))


def test_designs_on_both_sides_of_the_recombination_switch():
    tau = pulse_duration(DEFAULT_BEAD, 20.0)
    graphs = []
    for delay in (0.0, 0.0999 * tau, 0.1001 * tau, 0.5 * tau):
        G = y_merge(35.0, 10, 10)
        for s in ("source.upper", "source.lower"):
            G.nodes[s]["amplitude"] = 20.0
        G.nodes["source.lower"]["time"] = delay
        graphs.append(G)
    res = assert_same_as_scalar(graphs)
    assert res.words[:, 0, 2].tolist() == [1, 1, 0, 0]  # recombined, recombined, fallback, fallback


def test_unequal_amplitudes_fall_back_element_wise():
    graphs = []
    for ratio in (1.0, 1.0 + 1e-7, 1.0 + 1e-5):
        G = y_merge(35.0, 10, 10)
        G.nodes["source.upper"]["amplitude"] = 20.0
        G.nodes["source.lower"]["amplitude"] = 20.0 * ratio
        graphs.append(G)
    res = assert_same_as_scalar(graphs)
    assert res.words[:, 0, 2].tolist() == [1, 1, 0]


def test_honeycombs_and_lenses_equal_the_scalar_pass():
    assert_same_as_scalar([honeycomb(5, 6, alpha_deg=a) for a in (32.0, 40.0)])
    assert_same_as_scalar([focusing(3, alpha_deg=a) for a in (32.0, 40.0)])


def test_every_design_under_every_amplitude_follows_the_scaling_law():
    graphs = [paper_network(4, alpha_deg=a) for a in (33.0, 41.0)]
    batch = stack([compile_scene(G) for G in graphs])
    amps = np.array([0.5, 5.0, 50.0])
    res = propagate_batch(batch, amplitude=amps)
    assert res.log_amplitude.shape == (6, 5)
    for m, a in enumerate(amps):
        for b, G in enumerate(graphs):
            scalar = propagate(G, amplitude=float(a))
            np.testing.assert_allclose(res.log_amplitude[m * 2 + b], [r.log_amplitude for r in scalar.exits],
                                       rtol=1e-13, atol=1e-13)
            np.testing.assert_allclose(res.time[m * 2 + b], [r.time for r in scalar.exits], rtol=1e-13)


def test_scenes_of_another_topology_are_refused():
    with pytest.raises(GranularGraphError, match="scene 1 of the batch has another topology"):
        stack([compile_scene(paper_network(2)), compile_scene(paper_network(3))])
    with pytest.raises(GranularGraphError, match="amplitude must be"):
        propagate_batch(stack([compile_scene(y_split(35.0))]), amplitude=-1.0)
