"""The DEM: a Hertz chain's solitary wave, energy, convergence, junctions, symmetry, bad input.

Reference values: the seed's 48.7 N at 0.44 m/s and its quasi-particle
coefficients; the scaling laws F ~ v^(6/5), V ~ F^(1/6); the particle/contact
force ratio 0.7073239 measured independently with scipy (validation/solitary_wave).
"""

import math

import networkx as nx
import numpy as np
import pytest

from granular_graph import coefficients as coef
from granular_graph.contact import HERTZ
from granular_graph.dem import Stepper, build_model, simulate
from granular_graph.dem.analysis import chain_amplitude, exit_amplitude, leading_peak, pulse_train
from granular_graph.dem.io import read_netcdf
from granular_graph.dem.wave import contact_time
from granular_graph.errors import ExcitationError, GeometryError, GranularGraphError, SourceError
from granular_graph.materials import DEFAULT_BEAD
from granular_graph.solitary import PARTICLE_TO_CONTACT
from granular_graph.propagation import propagate
from granular_graph.topologies import add_chain, chain, corner, paper_network, y_merge, y_split

D = DEFAULT_BEAD.diameter


def speed_and_amplitude(res, first=10, last=30):
    f, t = res.chain_peaks("source", "exit")
    v = np.polyfit(t[first:last], np.arange(first, last) * D, 1)[0]
    return f[first:last].mean(), v, f


@pytest.fixture(scope="module")
def struck_chain():
    return simulate(chain(40), mode="3d")


def test_struck_chain_carries_a_constant_amplitude_close_to_the_seeds_48_7_n(struck_chain):
    amp, _, f = speed_and_amplitude(struck_chain)
    assert np.ptp(f[10:35]) / amp < 1e-4  # constant along the chain once formed
    assert amp == pytest.approx(48.7, rel=0.03)
    assert amp == pytest.approx(49.37289, rel=2e-5)  # the scipy reference of the same chain


def test_doubling_the_striker_speed_scales_amplitude_by_2_to_6_5_and_speed_by_2_to_1_5(struck_chain):
    a1, v1, _ = speed_and_amplitude(struck_chain)
    a2, v2, _ = speed_and_amplitude(simulate(chain(40), mode="3d", striker_velocity=0.88))
    assert a2 / a1 == pytest.approx(2 ** 1.2, rel=0.01)
    assert v2 / v1 == pytest.approx(2 ** 0.2, rel=0.01)


def test_particle_to_contact_force_ratio_of_the_solitary_wave():
    m = build_model(chain(30), mode="2d")
    dt = contact_time(0.5 * DEFAULT_BEAD.mass, m.contact_k[0], 0.44) / 1000
    st = Stepper(m, dt)
    beads = m.chain_beads["source", "exit"]
    probe = beads[15]
    pair = [c for c in range(len(m.contact_i)) if {m.contact_i[c], m.contact_j[c]} == {probe, beads[16]}][0]
    best_particle = best_contact = 0.0
    for _ in range(int(25 * D / 560 / dt / 20)):
        st.step(20)
        best_contact = max(best_contact, HERTZ.force(m.contact_k[pair], st.overlaps()[pair]))
        best_particle = max(best_particle, st.particle_force()[probe])
    # sampled every 20 steps: both maxima are within (20 dt / pulse duration)^2 ~ 1e-5 of the peak
    assert best_particle / best_contact == pytest.approx(PARTICLE_TO_CONTACT, rel=1e-4)


def test_stepper_leaves_its_model_unchanged_and_matches_simulate():
    m = build_model(chain(12), mode="3d")
    vel0 = m.vel.copy()
    res = simulate(chain(12), mode="3d", t_end=2e-4, dt=1e-7, probes=None)
    st = Stepper(m, 1e-7).step(res.steps)
    np.testing.assert_array_equal(m.vel, vel0)
    np.testing.assert_array_equal(st.pos, res.final_pos)
    assert st.time == pytest.approx(res.t_end, rel=1e-12)


def test_verlet_energy_error_stays_below_1e_minus_6_without_growth(struck_chain):
    e = struck_chain.energy
    drift = np.abs(e - e[0]) / e[0]
    assert drift.max() < 1e-6
    half = len(e) // 2
    assert drift[half:].max() <= 1.5 * drift[:half].max()  # bounded, not growing


T_RUN = 4e-4  # s: every run below ends exactly here, after a whole number of steps


def run_to(integrator, steps):
    return simulate(chain(24), mode="2d", integrator=integrator, dt=T_RUN / steps, t_end=T_RUN,
                    source="inject", amplitude=40.0, probes=None)


def state_errors(integrator, step_counts, reference):
    """Max bead-velocity error at t = T_RUN against a much finer RK4 run."""
    out = []
    for k in step_counts:
        r = run_to(integrator, k)
        assert r.steps == k and r.t_end == pytest.approx(T_RUN, rel=1e-12)
        out.append(np.abs(r.final_vel - reference.final_vel).max())
    return np.array(out)


@pytest.fixture(scope="module")
def reference_run():
    return run_to("rk4", 64000)


def test_verlet_converges_with_order_2(reference_run):
    errs = state_errors("verlet", [2000, 4000, 8000], reference_run)
    order = np.log2(errs[:-1] / errs[1:])
    assert order == pytest.approx([2.0, 2.0], abs=0.02)


def test_rk4_order_is_bounded_by_the_non_smooth_hertz_contact(reference_run):
    """F ~ delta^(3/2) is C1 where a contact closes (F'' diverges), so the solution is
    only C^(7/2) there and a step across a closing makes a local error O(dt^(7/2)):
    with O(1) such steps per contact, RK4 is order 3.5 asymptotically, not 4.  Their
    prefactor is small, so the measured order on this chain is 4.0 down to 1e-11 m/s
    errors (validation/dem_convergence shows the whole curve)."""
    errs = state_errors("rk4", [1000, 2000, 4000], reference_run)
    order = np.log2(errs[:-1] / errs[1:])
    assert np.all(order > 3.5) and np.all(order < 4.2)


@pytest.mark.parametrize("mode", ["3d", "2d"])
def test_symmetric_networks_give_equal_mirror_exits(mode):
    res = simulate(paper_network(3, branch_beads=8), mode=mode, safety=300)
    for j in range(2):
        a, b = exit_amplitude(res, f"exit.{j}"), exit_amplitude(res, f"exit.{3 - j}")
        assert a == pytest.approx(b, rel=1e-9)
        assert res.node_peak(f"exit.{j}")[1] == pytest.approx(res.node_peak(f"exit.{3 - j}")[1], rel=1e-9)


def junction_ratio(G, u_in, v_in, u_out, v_out, mode="3d"):
    res = simulate(G, mode=mode, source="inject", amplitude=40.0, safety=300)
    return chain_amplitude(res, u_out, v_out) / chain_amplitude(res, u_in, v_in)


def test_split_at_35_degrees_transmits_t_s_within_3_percent():
    ratio = junction_ratio(y_split(35.0, 20, 24), "source", "split", "split", "exit.upper")
    assert ratio == pytest.approx(coef.split(math.radians(35.0)), rel=0.03)


def test_recombination_at_35_degrees_transmits_t_m_within_3_percent():
    ratio = junction_ratio(y_merge(35.0, 24, 20), "source.upper", "merge", "merge", "exit")
    assert ratio == pytest.approx(coef.recombine(math.radians(35.0)), rel=0.03)


@pytest.mark.parametrize("mode", ["3d", "2d"])
def test_corner_at_35_degrees_transmits_t_c_within_6_percent(mode):
    ratio = junction_ratio(corner(35.0, 20, 24), "source", "corner", "corner", "exit", mode)
    assert ratio == pytest.approx(coef.corner(math.radians(35.0)), rel=0.06)


def test_injected_wave_arrives_with_the_requested_amplitude():
    res = simulate(chain(30), source="inject", amplitude=12.5, mode="2d")
    f, _ = res.chain_peaks("source", "exit")
    assert f[2:25].mean() == pytest.approx(12.5, rel=1e-4)


def test_exit_options_sensor_and_extension():
    ext = simulate(y_split(35.0, 10, 6), exit="extend", extension_beads=5, mode="2d")
    n_ext = sum(lab[0] == "extension" for lab in ext.model.labels)
    assert n_ext == 10
    assert ext.exits_table()[0]["amplitude"] == pytest.approx(ext.exits_table()[1]["amplitude"], rel=1e-9)
    sensor = simulate(chain(12), exit="sensor", mode="2d")
    assert len(sensor.model.wall_bead) == len(build_model(chain(12), mode="2d").wall_bead) + 1


def test_crossing_chains_are_refused_naming_the_overlapping_beads():
    G = nx.DiGraph()
    G.add_node("a", kind="source", pos=(0.0, 0.0))
    add_chain(G, "a", 0.0, 10, "exit", node="b")
    G.add_node("c", kind="source", pos=(5.5 * D, -5.5 * D))
    add_chain(G, "c", math.pi / 2, 10, "exit", node="d")
    with pytest.raises(GeometryError, match=r"bead \d+ of chain '.' -> '.' and bead \d+ of chain '.' -> '.' overlap"):
        build_model(G)


def test_too_large_dt_is_refused_with_the_largest_safe_value():
    with pytest.raises(GranularGraphError, match=r"dt = 1e-05 s cannot resolve a contact.*use dt <= 3\.\d+e-06 s"):
        simulate(chain(5), dt=1e-5)


@pytest.mark.parametrize("v", [0.0, -0.44, math.nan])
def test_zero_or_negative_striker_velocity_is_refused(v):
    with pytest.raises(ExcitationError, match="striker_velocity"):
        simulate(chain(5), striker_velocity=v)


def test_a_graph_the_schema_rejects_is_refused():
    G = chain(5)
    G.add_node("lonely", kind="source", pos=(1.0, 1.0))
    with pytest.raises(SourceError, match="'lonely' has no outgoing chain"):
        simulate(G)


def test_result_records_probes_energy_and_run_figures(tmp_path, struck_chain):
    r = struck_chain
    assert r.probe_force.shape == (len(r.probe_t), 1) and r.probe_force.max() > 0
    assert r.steps * r.dt == pytest.approx(r.t_end) and r.bead_steps_per_s > 0
    doc = r.to_dict()
    assert {"exits", "chains", "energy", "steps", "dt", "beads", "wall_time_s", "bead_steps_per_s"} <= set(doc)
    assert doc["chains"][0]["t_last"] > doc["chains"][0]["t_first"]
    path = tmp_path / "run.nc"
    r.write(path)
    back = read_netcdf(path)
    np.testing.assert_array_equal(back["peak_force"], r.peak_force)
    assert back["steps"] == r.steps and back["bead_label"][0] == "node source"


def test_leading_pulse_is_the_first_peak_not_the_largest():
    """A weak pulse reaches the merge first and a strong one later: both go down the exit
    chain, and the leading pulse recorded there is the weak, first one."""
    G = y_merge(35.0, 20, 20)
    G.nodes["source.upper"]["striker_velocity"] = 0.2
    G.nodes["source.lower"]["striker_velocity"] = 0.44
    G.nodes["source.lower"]["time"] = 400e-6  # a free flight: too late to catch up in 20 beads
    res = simulate(G, mode="2d", safety=300, probes=["exit"], t_end=1.6e-3)
    analytic = propagate(G, leading_only=False).chains["merge", "exit"]
    assert len(analytic) == 2 and analytic[0].amplitude < analytic[1].amplitude
    lead = chain_amplitude(res, "merge", "exit")
    assert lead == pytest.approx(analytic[0].amplitude, rel=0.06)
    # the probe history at the exit shows the train: the first peak, then the larger one
    peaks, times = pulse_train(res.probe_t, res.probe_force[:, 0], 0.2 * analytic[0].amplitude)
    assert len(peaks) >= 2 and peaks[1] > peaks[0]  # (at the free end bead, both read low)
    first, _ = leading_peak(res.probe_t, res.probe_force[:, 0], 0.2 * analytic[0].amplitude)
    assert first == pytest.approx(peaks[0])


def test_delayed_injected_source_is_refused():
    G = y_merge(35.0, 10, 10)
    G.nodes["source.lower"]["time"] = 1e-4
    with pytest.raises(SourceError, match="'source.lower' starts at time"):
        build_model(G, source="inject", amplitude=10.0)


def test_online_leading_peaks_match_the_recorded_histories():
    res = simulate(y_split(40.0, 12, 12), mode="3d", probes="all", probe_stride=1, safety=300)
    for i in (res.model.node_bead["exit.upper"], res.model.chain_beads["split", "exit.lower"][5]):
        k = list(res.probe_beads).index(i)
        f, t = leading_peak(res.probe_t, res.probe_force[:, k], 0.5 * res.peak_force[i])
        assert f == pytest.approx(res.peak_force[i], rel=1e-9) and t == pytest.approx(res.peak_time[i], rel=1e-9)


def test_progress_bar_only_when_asked_or_on_a_terminal(capsys):
    simulate(chain(10), mode="2d")  # pytest's stderr is not a terminal: no bar by default
    assert capsys.readouterr().err == ""
    simulate(chain(10), mode="2d", progress=False)
    assert capsys.readouterr().err == ""
    simulate(chain(10), mode="2d", progress=True)  # a forced bar goes to stderr and closes
    err = capsys.readouterr().err
    assert err and "Traceback" not in err


def test_corner_without_backing_wall_loses_more_than_with_it():
    G = corner(35.0, 20, 20)
    backed = simulate(G, source="inject", amplitude=40.0, safety=300)
    bare = simulate(G, source="inject", amplitude=40.0, safety=300, corner_backing=False)
    assert len(bare.model.wall_bead) == len(backed.model.wall_bead) - 1
    assert chain_amplitude(bare, "corner", "exit") < chain_amplitude(backed, "corner", "exit")


@pytest.mark.parametrize("G, options", [
    (paper_network(3, branch_beads=8), {"mode": "2d"}),
    (y_merge(35.0, 12, 10), {"source": "inject", "amplitude": 40.0}),
])
def test_the_dems_own_estimate_records_the_same_leading_pulses_as_the_analytic_one(G, options):
    """Thresholds from the DEM's own estimate err low, the analytic ones sit at 0.2 of the pulse:
    every junction and chain bead records the same leading pulse either way."""
    own = simulate(G, safety=300, probes=None, **options)
    analytic = propagate(G, **{k: v for k, v in options.items() if k == "amplitude"})
    ref = simulate(G, safety=300, probes=None, expected=analytic, **options)
    graph_beads = [i for i, lab in enumerate(own.model.labels) if lab[0] in ("node", "chain")]
    np.testing.assert_allclose(own.peak_force[graph_beads], ref.peak_force[graph_beads], rtol=1e-4)
    assert own.t_end > max(t for _, t in map(own.node_peak, G)) and own.settings["estimate"] == "own"
    assert ref.settings["estimate"] == "expected"


def test_the_dem_does_not_import_the_analytic_pass():
    import ast
    from pathlib import Path

    import granular_graph.dem as dem

    for path in Path(dem.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [getattr(node, "module", None) or ""] + [a.name for a in node.names]
                assert not any("propagation" in n for n in names), f"{path.name} imports the analytic pass"


def test_expected_must_be_the_scenes_analytic_result():
    with pytest.raises(GranularGraphError, match="expected= must be the analytic result of this scene"):
        simulate(chain(5), expected=propagate(y_split(35.0)))
