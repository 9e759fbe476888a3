"""The 1e6-bead honeycomb in 2d, run to its exits: wall time, memory, build against run.

Run:  python validation/dem_performance/big_run.py [BEADS]   (default 1e6; tens of minutes on 2 cores)

The scene is dem_scale.py's: ``honeycomb(rows, 24, excite="all", lead_beads=20)`` with the rows that
give about BEADS beads (6-bead branches, every left terminal a source, a source-to-exit path of about
380 beads), run by ``simulate(G, mode="2d", max_bead_steps=None, probes="exits", until="exits")``:
threads (it is above PARALLEL_BEADS), blocks of sleeping beads, and a stop once every exit's leading
pulse is recorded.  Writes ``honeycomb_<BEADS>.json`` beside this file (the performance section of
docs/validation.md reads ``honeycomb_1e6.json``): beads, steps (and the end-time estimate's),
wall times of the graph, of build + setup and of the run, ns per bead-step over every bead, peak RSS,
the exits reached.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numba
import numpy as np

HERE = Path(__file__).resolve().parent


def main() -> None:
    if str(HERE.parent.parent) not in sys.path:
        sys.path.insert(0, str(HERE.parent.parent))
    from granular_graph.dem import simulate
    from validation.benchmarks.dem_scale import rows_for, scene

    target = float(sys.argv[1]) if len(sys.argv) > 1 else 1e6
    rows = rows_for(target)
    t0 = time.perf_counter()
    G = scene(rows)
    t_graph = time.perf_counter() - t0
    marks, est = {}, []

    def on_estimate(e):
        marks["setup_done"] = time.perf_counter()
        est.append(e)

    t1 = time.perf_counter()
    # the progress bar (stderr) shows the steps done against the end-time estimate's, which the run
    # stops well short of: the exits' leading pulses are recorded long before that estimate
    r = simulate(G, mode="2d", max_bead_steps=None, probes="exits", until="exits", on_estimate=on_estimate,
                 progress=True)
    total = time.perf_counter() - t1
    setup = marks["setup_done"] - t1
    ex = [r.model.node_bead[x] for x in G if G.out_degree(x) == 0]
    out = dict(rows=rows, beads=int(r.model.n_beads), graph_s=t_graph, build_and_setup_s=setup,
               run_wall_s=r.wall_time_s, total_s=total, steps=int(r.steps), planned_steps=int(est[0].steps),
               dt=r.dt, ns_per_bead_step=1e9 * r.wall_time_s / (r.steps * r.model.n_beads), exits=len(ex),
               exits_with_pulse=int(np.isfinite(r.peak_force[ex]).sum()),
               exit_peak_mean=float(np.nanmean(r.peak_force[ex])),
               peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
               build_over_run=(t_graph + setup) / r.wall_time_s,
               command=f"python validation/dem_performance/big_run.py {target:g}", commit=_commit(),
               threads=numba.get_num_threads(),
               date=datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"))
    print(json.dumps(out, indent=1))
    print(f"target: every exit reached: {out['exits_with_pulse']} of {out['exits']}; build under 10 % of the run: "
          f"{100 * out['build_over_run']:.2f} % ({'met' if out['build_over_run'] < 0.1 else 'missed'}); memory per "
          "bead: validation/benchmarks/dem_scale.py (the arrays a run holds; the peak RSS above includes the graph)")
    name = "1e6" if target == 1e6 else f"{int(target)}"
    (HERE / f"honeycomb_{name}.json").write_text(json.dumps(out, indent=1) + "\n")


def _commit() -> str | None:
    """The repository's commit the run measured (None outside a git checkout)."""
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


if __name__ == "__main__":
    main()
