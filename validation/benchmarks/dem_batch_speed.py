"""Many small DEM runs at once: ``simulate_many`` against one ``simulate`` call per scene.

Run:  python validation/benchmarks/dem_batch_speed.py [--scenes 1000] [--no-library]

1. Single-junction runs: ``y_split(alpha, 10, 13)`` (41 beads in 2d and 3d, 22,352 steps at the
   default time step), ``alpha`` spread over 30-45 degrees, ``--scenes`` of them (default 1000),
   2d and 3d.  One ``simulate()`` call per scene against ``simulate_many()`` of the same scenes,
   timed in alternating blocks of 250 scenes (the machine's load hits both alike); printed:
   scenes per second, the ratio, and the kernel's nanoseconds per bead-step alone and in a batch.
   Every batched result is checked against its single run (peak forces bit for bit).
2. The junction library of ``validation/benchmarks/calibrated_speed.py`` (the paper network's
   junctions, N = 1..6 at 35 degrees, 6-bead branches, 3d; 245 DEM runs, two merge surfaces
   of 121 runs each) built from nothing: its runs one ``simulate()`` each (before), then through
   ``simulate_many`` (after, what the library does); the two libraries' numbers compared.
All single core (numba kernels are serial).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

if not __package__:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import numpy as np  # noqa: E402

import granular_graph.dem as dem  # noqa: E402
from granular_graph.dem import simulate, simulate_many  # noqa: E402
from granular_graph.topologies import y_split  # noqa: E402

BLOCK = 250
TARGET = 5.0  # batched / one call per scene, the issue "DEM at scale"


def junctions(n: int) -> list:
    return [y_split(30.0 + 15.0 * k / max(1, n - 1), 10, 13) for k in range(n)]


def one_by_one(graphs, *, expected=None, **options):
    """simulate_many's contract, one simulate() call per scene: the path before batching."""
    expected = [None] * len(graphs) if expected is None else expected
    return [simulate(G, expected=e, **options) for G, e in zip(graphs, expected)]


def junction_runs(n: int, mode: str) -> dict:
    scenes = junctions(n)
    simulate_many(scenes[:2], mode=mode)  # compile outside the timings
    single_s = batch_s = kernel_single = kernel_batch = 0.0
    bead_steps = batches = 0
    for start in range(0, n, BLOCK):
        block = scenes[start:start + BLOCK]
        t = time.perf_counter()
        alone = one_by_one(block, mode=mode)
        single_s += time.perf_counter() - t
        t = time.perf_counter()
        batched = simulate_many(block, mode=mode)
        batch_s += time.perf_counter() - t
        for a, b in zip(alone, batched):
            assert np.array_equal(a.peak_force, b.peak_force, equal_nan=True) and a.steps == b.steps
        kernel_single += sum(r.wall_time_s for r in alone)
        kernel_batch += sum(r.wall_time_s for r in batched)
        bead_steps += sum(r.steps * r.model.n_beads for r in alone)
        batches += len({id(r.settings["batch"]) for r in batched})
    return {"mode": mode, "scenes": n, "beads": alone[0].model.n_beads, "steps": alone[0].steps,
            "batches": batches, "single_s": single_s, "batch_s": batch_s,
            "ns_single": 1e9 * kernel_single / bead_steps, "ns_batch": 1e9 * kernel_batch / bead_steps}


def library(runner) -> tuple[float, dict, str]:
    from granular_graph.calibration import JunctionLibrary
    from granular_graph.compile import compile_scene
    from granular_graph.topologies import paper_network

    saved = dem.simulate_many
    dem.simulate_many = runner  # the library looks it up when it measures
    try:
        folder = tempfile.mkdtemp(prefix="gg-junctions-")
        lib = JunctionLibrary(folder)
        t = time.perf_counter()
        for n in range(1, 7):
            compile_scene(paper_network(n, 35.0, 6), "calibrated", lib)
        seconds = time.perf_counter() - t
    finally:
        dem.simulate_many = saved
    entries = {p.name: json.loads(p.read_text()) for p in Path(folder).glob("*.json")}
    return seconds, entries, lib.stats.describe()


def _numbers(v, path=""):
    if isinstance(v, dict):
        for k in sorted(v):
            yield from _numbers(v[k], f"{path}.{k}")
    elif isinstance(v, list):
        for i, x in enumerate(v):
            yield from _numbers(x, f"{path}[{i}]")
    else:
        yield path, v


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=1000, help="single-junction runs per mode (default 1000)")
    ap.add_argument("--no-library", action="store_true", help="skip the junction library (about a minute)")
    args = ap.parse_args()
    print(f"{args.scenes} single-junction runs, y_split(30..45 deg, 10, 13), default dt, one simulate() per scene "
          "against simulate_many()")
    print(f"{'mode':>4} {'beads':>5} {'steps':>6} {'batches':>7} {'single scenes/s':>15} {'batched scenes/s':>16} "
          f"{'ratio':>5} {'ms/scene single':>15} {'batched':>7} {'kernel ns/bead-step single':>26} {'batched':>7}")
    for mode in ("2d", "3d"):
        r = junction_runs(args.scenes, mode)
        n = r["scenes"]
        print(f"{mode:>4} {r['beads']:>5} {r['steps']:>6} {r['batches']:>7} {n / r['single_s']:>15.1f} "
              f"{n / r['batch_s']:>16.1f} {r['single_s'] / r['batch_s']:>5.2f} {1e3 * r['single_s'] / n:>15.2f} "
              f"{1e3 * r['batch_s'] / n:>7.2f} {r['ns_single']:>26.1f} {r['ns_batch']:>7.1f}")
        ratio = r["single_s"] / r["batch_s"]
        print(f"     target >= {TARGET:g}x the throughput of one call per scene: {ratio:.2f}x "
              f"({'met' if ratio >= TARGET else 'missed'})")
    if args.no_library:
        return
    print("\njunction library of paper_network(N = 1..6, 35 deg, 6-bead), 3d, from nothing")
    before, old, stats_old = library(one_by_one)
    after, new, stats_new = library(simulate_many)
    print(f"  before (one simulate() per run): {before:.1f} s; {stats_old}")
    print(f"  after (simulate_many):           {after:.1f} s; {stats_new}")
    print(f"  ratio {before / after:.2f}")
    assert sorted(old) == sorted(new), "the two libraries hold other junctions: their cache keys differ"
    worst = {}
    for name in old:
        a, b = dict(_numbers(old[name]["value"])), dict(_numbers(new[name]["value"]))
        for path, x in a.items():
            table = path.split("[")[0] or old[name]["key"]["junction"]
            worst[table] = max(worst.get(table, 0.0), abs(b[path] - x))
    print("  same cache keys (file names); largest difference of a stored number, per table: "
          + ", ".join(f"{k} {v:.2g}" for k, v in sorted(worst.items())))
    if not all(math.isfinite(v) for v in worst.values()):  # pragma: no cover
        raise SystemExit("a library number is not finite")


if __name__ == "__main__":
    main()
