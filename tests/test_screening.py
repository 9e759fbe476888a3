"""screen(): grids, objectives, executors (a process pool, a Dask cluster), resume, killed workers."""

import functools
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd
import pytest

from granular_graph.errors import GranularGraphError, SceneError
from granular_graph.propagation import propagate
from granular_graph.screening import OBJECTIVES, design_grid, load_sweep, screen
from granular_graph.topologies import from_spec

BASE = {"network": {"builder": "paper_network", "levels": 2, "branch_beads": 6}}
VARY = {"levels": [2, 3], "alpha_deg": {"start": 30.0, "stop": 45.0, "num": 4}}


def test_grid_rows_carry_their_parameters_and_the_objective_of_the_pass():
    df = screen(BASE, VARY, objective="middle_exit_amplitude")
    assert list(df.columns) == ["levels", "alpha_deg", "objective", "key"]
    assert len(df) == 8 and df["key"].is_unique
    for rec in df.to_dict("records"):
        G = from_spec({"network": {**BASE["network"], "levels": rec["levels"], "alpha_deg": rec["alpha_deg"]}})
        assert rec["objective"] == OBJECTIVES["middle_exit_amplitude"](propagate(G))


def test_built_in_objectives_measure_what_they_say():
    G = from_spec({"network": {**BASE["network"], "levels": 4}})
    res = propagate(G)
    assert OBJECTIVES["max_exit_amplitude"](res) == res.exit("exit.2").amplitude
    assert OBJECTIVES["arrival_spread"](res) == res.exit("exit.0").time - res.exit("exit.2").time
    assert OBJECTIVES["exit_spread"](res) > 0  # amplitudes fall off to the sides


def test_process_pool_gives_the_same_rows_as_in_process():
    serial = screen(BASE, VARY)
    with ProcessPoolExecutor(2) as pool:
        parallel = screen(BASE, VARY, executor=pool, chunk=3)
    pd.testing.assert_frame_equal(serial, parallel)


def test_an_interrupted_sweep_resumes_without_recomputing(tmp_path):
    out = tmp_path / "rows.csv"
    calls = []

    def counting(res):
        calls.append(1)
        return OBJECTIVES["max_exit_amplitude"](res)

    designs = design_grid(VARY)
    screen(BASE, designs[:3], out=out, objective=counting)  # "interrupted" after three designs
    assert len(calls) == 3
    full = screen(BASE, VARY, out=out, objective=counting)
    assert len(calls) == 8  # only the five missing designs were evaluated
    again = screen(BASE, VARY, out=out, objective=counting)
    assert len(calls) == 8 and len(pd.read_csv(out)) == 8
    pd.testing.assert_frame_equal(full, again, check_dtype=False)
    reference = screen(BASE, VARY)
    assert list(full["objective"]) == pytest.approx(list(reference["objective"]), rel=1e-15)


def test_bad_sweeps_are_refused_naming_the_key(tmp_path):
    with pytest.raises(GranularGraphError, match="objective 'loudness' is unknown"):
        screen(BASE, VARY, objective="loudness")
    with pytest.raises(SceneError, match=r"vary\.alpha_deg\.num must be"):
        screen(BASE, {"alpha_deg": {"start": 30, "stop": 40, "num": 0}})
    with pytest.raises(SceneError, match=r"network: alpha_deg must be"):
        screen(BASE, {"alpha_deg": [120.0]})
    sweep = tmp_path / "s.toml"
    sweep.write_text('[network]\nbuilder = "paper_network"\nlevels = 2\n[vary]\nalpha_deg = [30.0]\n'
                     '[objective]\nname = "volume"\n')
    with pytest.raises(SceneError, match="objective.name = 'volume' is unknown"):
        load_sweep(sweep)


@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=None)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def test_dask_cluster_gives_the_same_rows_as_the_local_executor(dask_client):
    local = screen(BASE, VARY)
    remote = screen(BASE, VARY, executor=dask_client.get_executor(), chunk=2)
    pd.testing.assert_frame_equal(local, remote)


def _kill_once(res, marker):
    # Kills its worker process the first time it runs anywhere (the marker file remembers).
    path = Path(marker)
    if not path.exists():
        path.write_text("killed")
        os._exit(1)
    return OBJECTIVES["max_exit_amplitude"](res)


def test_a_worker_killed_mid_sweep_loses_and_duplicates_no_row(dask_client, tmp_path):
    marker = tmp_path / "killed"
    out = tmp_path / "rows.csv"
    objective = functools.partial(_kill_once, marker=str(marker))
    df = screen(BASE, VARY, executor=dask_client.get_executor(), chunk=1, out=out, objective=objective)
    assert marker.exists()  # a worker did die
    written = pd.read_csv(out)
    assert len(df) == 8 and df["key"].is_unique
    assert len(written) == 8 and written["key"].is_unique
    assert list(df["objective"]) == list(screen(BASE, VARY)["objective"])


def test_dem_campaigns_go_through_the_same_executor():
    base = {"network": {"builder": "y_split", "entry_beads": 12, "branch_beads": 12}}
    vary = {"alpha_deg": [35.0, 45.0]}
    with ProcessPoolExecutor(2) as pool:
        dem = screen(base, vary, model="dem", dem_options={"mode": "2d", "safety": 200}, executor=pool, chunk=1)
    analytic = screen(base, vary)
    assert len(dem) == 2 and set(dem["key"]).isdisjoint(analytic["key"])  # a DEM row is another design
    for a, d in zip(analytic["objective"], dem["objective"]):
        assert d == pytest.approx(a, rel=0.03)  # the split at these angles: DEM within 3 % of T_S


def test_cli_screen_runs_on_a_dask_scheduler(dask_client, capsys):
    import json

    from granular_graph.cli import main

    address = dask_client.scheduler.address
    assert main(["screen", "examples/sweep_angles.toml", "--executor", f"dask:{address}", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    local = screen(*load_sweep("examples/sweep_angles.toml")[:2], objective="middle_exit_amplitude")
    assert [r["objective"] for r in rows] == list(local["objective"])


def test_a_sweep_file_may_name_its_scene_file(tmp_path):
    scene = tmp_path / "net.toml"
    scene.write_text('[network]\nbuilder = "paper_network"\nlevels = 2\n')
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('scene = "net.toml"\n[vary]\nalpha_deg = [30.0, 40.0]\n[objective]\nname = "arrival_spread"\n')
    base, vary, objective = load_sweep(sweep)
    assert base == {"network": {"builder": "paper_network", "levels": 2}} and objective == "arrival_spread"
    df = screen(base, vary, objective=objective)
    assert len(df) == 2 and (df["objective"] > 0).all()


def test_output_file_kinds_are_checked_up_front(tmp_path):
    with pytest.raises(GranularGraphError, match=r"give a \.csv or \.parquet file"):
        screen(BASE, VARY, out=tmp_path / "rows.xlsx")
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        with pytest.raises(GranularGraphError, match="Parquet needs pyarrow"):
            screen(BASE, VARY, out=tmp_path / "rows.parquet")
    else:
        df = screen(BASE, VARY, out=tmp_path / "rows.parquet")
        assert len(pd.read_parquet(tmp_path / "rows.parquet")) == len(df)
