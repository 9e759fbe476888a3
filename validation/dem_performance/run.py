"""DEM performance: cost per bead-step, threads, batches, frozen beads, LAMMPS, and scale to 1e6 beads.

Run:  python validation/dem_performance/run.py [--quick]   (or: python validation/report.py --case dem_performance)

Every figure comes from the benchmark scripts' own functions (validation/benchmarks/), in this one
process, one after the other:

* ``dem_speed.py``: the 2000-bead steel chain struck at 0.44 m/s (safety 150, amplitude within 1e-5
  of the scipy reference), ns per bead-step over every bead of the chain, also with ``freeze=1e-6``;
  and a 10,000-bead chain with every bead awake (no sleeping beads to skip);
* ``lammps_chain.py`` (when LAMMPS is installed): LAMMPS on the same chain, same dt and steps, one
  rank, ``pair_style granular`` Hertz;
* ``dem_parallel.py``: awake chains of 1e5 beads (``--quick``: 2e4) on 1 and 2 threads, their
  states compared bit for bit;
* ``dem_profile.py``: each pass of the velocity Verlet step timed alone on a state of the run (the
  2000-bead chain; a 1e6-bead awake chain), one thread: where a step's time goes;
* ``dem_batch_speed.py``: single-junction runs one ``simulate`` call each against one
  ``simulate_many`` call;
* ``dem_freeze.py``: quiet beads frozen (``freeze=1e-6``) against the full run;
* ``dem_scale.py``: graph, validate, build_model and setup against bead count (honeycombs, 2d), and
  memory per bead (the arrays a run holds; ``dem_scale.py`` run alone also prints what the OS counts); the full 1e6-bead run takes an hour or more: its figures come from
  ``validation/dem_performance/honeycomb_1e6.json`` (or ``honeycomb_1e6_partial.json``, a run
  stopped before its exits), written by ``big_run.py`` with the command and the date in it.

Wall times on a 2-core machine that other work may share: the load average is printed with them.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numba
import numpy as np

HERE = Path(__file__).resolve().parent
BIG = HERE / "honeycomb_1e6.json"
PARTIAL = HERE / "honeycomb_1e6_partial.json"  # a run stopped by hand before its exits
SMALLER = HERE / "honeycomb_100000.json"


def run(quick: bool = False) -> dict:
    from validation.benchmarks import dem_batch_speed, dem_freeze, dem_parallel, dem_profile, dem_scale, dem_speed

    out = {"load": os.getloadavg()[0]}
    dem_speed.chain_run(20, "2d")
    dem_speed.chain_run(20, "3d")
    chains = {}
    for mode in ("2d", "3d"):
        r, f = dem_speed.chain_run(2000, mode, safety=150, probes=None)
        amp = float(f[900:1100].mean())
        chains[mode] = {"ns": 1e9 / r.bead_steps_per_s, "amp_err": amp / dem_speed.REFERENCE_F - 1, "run": r}
        fr, ff = dem_speed.chain_run(2000, mode, safety=150, probes=None, freeze=1e-6)
        chains[mode]["ns_freeze"] = 1e9 / fr.bead_steps_per_s
        chains[mode]["amp_err_freeze"] = float(ff[900:1100].mean()) / dem_speed.REFERENCE_F - 1
    out["chain"] = {m: {k: v for k, v in c.items() if k != "run"} for m, c in chains.items()}
    out["awake"] = {m: dem_parallel.awake_chain_cost(10_000, m, 1, 1000 if quick else 5000)[0] for m in ("2d", "3d")}
    out["lammps"] = {}
    try:
        from validation.benchmarks.lammps_chain import find_lammps, run_model

        lammps = find_lammps()
    except Exception as e:  # noqa: BLE001  (LAMMPS without GRANULAR: reported, not fatal)
        lammps, out["lammps_error"] = None, str(e)
    if lammps is not None:
        for mode, c in chains.items():
            r = c["run"]
            steps = r.steps if not quick else 20_000
            lr = run_model(r.model, dt=r.dt, steps=steps, lammps=lammps)
            out["lammps"][mode] = {"lammps_ns": lr.ns_per_bead_step, "ours_ns": c["ns"],
                                   "ratio": lr.ns_per_bead_step / c["ns"]}
    n = 20_000 if quick else 100_000
    out["threads"] = {}
    for mode in ("2d", "3d"):
        one, a = dem_parallel.awake_chain_cost(n, mode, 1, 200 if quick else 400)
        two, b = dem_parallel.awake_chain_cost(n, mode, 2, 200 if quick else 400)
        out["threads"][mode] = {"beads": n, "ns_1": one, "ns_2": two, "speedup": one / two,
                                "identical": bool(np.array_equal(a, b))}
    numba.set_num_threads(1)
    try:
        out["profile"] = {title: dem_profile.passes(st, 100 if st.model.n_beads < 10**5 else 10)
                          for title, st in dem_profile.scenes(big=not quick)}
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    k = 50 if quick else 300
    out["batch"] = {m: {key: v for key, v in dem_batch_speed.junction_runs(k, m).items() if np.isscalar(v)}
                    for m in ("2d", "3d")}
    out["freeze"] = {}
    for name, G, kw in dem_freeze.scenes():
        if quick and "2000" in name:
            continue
        out["freeze"][name] = dem_freeze.compare(G, 1e-6, **kw)
    sizes = (1e3, 1e4) if quick else (1e3, 1e4, 1e5, 1e6)
    out["scale"] = []
    for s in sizes:
        m = dem_scale.measure(dem_scale.rows_for(s), run=False)
        row = {k: v for k, v in m.items() if np.isscalar(v)}
        row["stepper_bytes"] = sum(m["stepper_bytes"].values())  # its own arrays (not the model's)
        out["scale"].append(row)
    out["big"] = json.loads(BIG.read_text()) if BIG.exists() else None
    out["big_partial"] = json.loads(PARTIAL.read_text()) if PARTIAL.exists() and not BIG.exists() else None
    out["smaller"] = json.loads(SMALLER.read_text()) if SMALLER.exists() else None
    return out


def summary(res: dict) -> str:
    c, a = res["chain"], res["awake"]
    lines = [f"Load average {res['load']:.1f} at the start (2 cores).", "",
             "| | 2d | 3d | target |", "|---|---|---|---|",
             f"| 2000-bead chain, ns per bead-step | {c['2d']['ns']:.2f} | {c['3d']['ns']:.2f} | <= 5 / <= 7 |",
             f"| amplitude error against the reference | {c['2d']['amp_err']:.1e} | {c['3d']['amp_err']:.1e} | 1e-5 |",
             f"| 10,000 awake beads, ns per bead-step | {a['2d']:.2f} | {a['3d']:.2f} | |"]
    if "ns_freeze" in c["2d"]:
        lines.append(f"| same 2000-bead chain, `freeze=1e-6` (off by default), ns per bead-step; amplitude error | "
                     f"{c['2d']['ns_freeze']:.2f}; {c['2d']['amp_err_freeze']:.1e} | "
                     f"{c['3d']['ns_freeze']:.2f}; {c['3d']['amp_err_freeze']:.1e} | |")
    if res["lammps"]:
        lm = res["lammps"]
        lines.append(f"| LAMMPS, same chain, ns per bead-step | {lm['2d']['lammps_ns']:.1f} | {lm['3d']['lammps_ns']:.1f} | |")
        lines.append(f"| LAMMPS / this DEM | {lm['2d']['ratio']:.2f}x | {lm['3d']['ratio']:.2f}x | >= 6x / >= 4x |")
    else:
        lines.append("| LAMMPS | not installed | | |")
    t = res["threads"]
    lines.append(f"| {t['2d']['beads']:,} awake beads, 1 -> 2 threads | {t['2d']['speedup']:.2f}x | "
                 f"{t['3d']['speedup']:.2f}x | >= 1.8x at 1e5 |")
    lines.append(f"| same state on 1 and 2 threads, bit for bit | {t['2d']['identical']} | {t['3d']['identical']} | |")
    b = res["batch"]
    ratio = lambda d: d["single_s"] / d["batch_s"]  # noqa: E731
    lines.append(f"| junction runs batched / one call each | {ratio(b['2d']):.2f}x | {ratio(b['3d']):.2f}x | >= 5x |")
    prof = res.get("profile")
    if prof:
        from validation.benchmarks.dem_profile import PARTS

        titles = list(prof)
        lines += ["", "Where a step's time goes (`dem_profile.py`: each pass of the kernel timed alone on a state of "
                  "the run, one thread, ns per bead-step over every bead):", "",
                  "| pass | " + " | ".join(titles) + " |", "|---" * (len(titles) + 1) + "|"]
        for k in PARTS:
            lines.append(f"| {k} | " + " | ".join(f"{prof[t][k]:.2f} ({100 * prof[t][k] / sum(prof[t][q] for q in PARTS):.0f} %)"
                                                  for t in titles) + " |")
        lines.append("| sum | " + " | ".join(f"{sum(prof[t][q] for q in PARTS):.2f}" for t in titles) + " |")
        lines.append("| fused: kick, trackers, next kick + drift in one pass | "
                     + " | ".join(f"{prof[t]['fused']:.2f} (apart: {prof[t]['kick'] + prof[t]['trackers'] + prof[t]['kick + drift']:.2f})"
                                  for t in titles) + " |")
        lines.append("| whole step (`Stepper.step`) | " + " | ".join(f"{prof[t]['whole step']:.2f}" for t in titles) + " |")
    lines += ["", "Frozen beads (`freeze=1e-6`) against the full run:", "",
              "| scene | beads | frozen | leading peaks, max rel. error | traces, max error / largest force | full s | frozen s |",
              "|---|---|---|---|---|---|---|"]
    for name, r in res["freeze"].items():
        lines.append(f"| {name} | {r['beads']} | {r['frozen']} | {r['leading_max_rel']:.1e} | {r['traces_max_rel']:.1e} "
                     f"| {r['wall_full_s']:.2f} | {r['wall_frozen_s']:.2f} |")
    lines += ["", "From graph to model (2d honeycombs, 24 columns, CPU s; memory of the model and the stepper's arrays; "
              "in use: the model less its untouched calloc'd zeros, plus the stepper, blocks and the kernel's "
              "half-kick factors included; target <= 300 B a bead):",
              "", "| beads | graph | validate | build_model | setup | model B/bead | stepper's own B/bead | in use B/bead |",
              "|---|---|---|---|---|---|---|---|"]
    for s in res["scale"]:
        per = lambda key: s.get(key, 0) / max(1, s["beads"])  # noqa: E731
        lines.append(f"| {s['beads']:,} | {s.get('graph_cpu', s.get('graph', 0)):.3f} | {s.get('validate_cpu', 0):.3f} | "
                     f"{s.get('build_model_cpu', 0):.3f} | {s.get('setup_cpu', 0):.3f} | {per('model_bytes'):.0f} | "
                     f"{per('stepper_bytes'):.0f} | {per('resident_bytes'):.0f} |")
    for big in (res.get("smaller"),):
        if big:
            lines += ["", f"A {big['beads']:,}-bead honeycomb to its exits (`{big.get('command', '')}`, "
                      f"{big.get('date', '')}): {big['steps']:,} steps (the end-time estimate: {big['planned_steps']:,}), "
                      f"run {big['run_wall_s']:.0f} s wall ({big['ns_per_bead_step']:.2f} ns per bead-step, every bead "
                      f"counted), graph {big['graph_s']:.1f} s and build + setup {big['build_and_setup_s']:.1f} s "
                      f"({100 * big['build_over_run']:.2f} % of the run), peak RSS {big['peak_rss_mb']:.0f} MB, "
                      f"{big['exits_with_pulse']} of {big['exits']} exits reached."]
    part = res.get("big_partial")
    if part:
        rest = part["steps_needed_estimate"] - part["steps_done"]
        lines += ["", f"The 1e6-bead run ({part['beads']:,} beads, `{part['command']}`, {part['date']}) was "
                  f"{part['status']}: {part['steps_done']:,} of at least {part['steps_needed_estimate']:,} steps in "
                  f"{part['run_wall_s']:.0f} s ({part['wall_ns_per_bead_step_so_far']:.1f} ns per bead-step on "
                  f"{part['threads']} threads, {part['load']}); at least {rest:,} steps were left. Graph, validate, build, "
                  f"setup and compilation took {part['graph_build_setup_compile_s']:.0f} s in all, "
                  f"{100 * part['graph_build_setup_compile_s'] / part['run_wall_s']:.1f} % of the part run. "
                  f"Peak RSS {part['rss_mb']:.0f} MB ({part['rss_bytes_per_bead']:.0f} B a bead, the networkx "
                  f"graph and the interpreter included). Basis of the step count: {part['steps_needed_basis']}."]
    big = res.get("big")
    if big:
        where = f", commit {big['commit']}" if big.get("commit") else ""
        threads = f" on {big['threads']} threads" if big.get("threads") else ""
        lines += ["", f"The 1e6-bead run to its exits (`{big.get('command', '')}`, {big.get('date', '')}{where}): "
                  f"{big['beads']:,} beads, {big['steps']:,} steps (the end-time estimate: {big['planned_steps']:,}; "
                  f"`until=\"exits\"` stops once every exit's leading pulse is recorded), run "
                  f"{big['run_wall_s']:.0f} s wall{threads} ({big['ns_per_bead_step']:.2f} ns per bead-step, every "
                  f"bead counted), graph {big['graph_s']:.1f} s and build + setup {big['build_and_setup_s']:.1f} s "
                  f"({100 * big['build_over_run']:.2f} % of the run; target under 10 %), peak RSS "
                  f"{big['peak_rss_mb']:.0f} MB ({big['peak_rss_mb'] * 2**20 / big['beads']:.0f} B a bead, the "
                  f"networkx graph, the build's temporaries and the interpreter included), "
                  f"{big['exits_with_pulse']} of {big['exits']} exits reached (mean leading peak "
                  f"{big['exit_peak_mean']:.1f} N)."]
    return "\n".join(lines)


def figures(res: dict, outdir: Path) -> list[Path]:
    from validation.benchmarks import dem_scale

    if len(res["scale"]) < 2:
        return []
    path = Path(outdir) / "dem_scale.png"
    dem_scale.figure(res["scale"], str(path))
    return [path]


def main() -> None:
    import argparse

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    args = p.parse_args()
    t = time.perf_counter()
    res = run(args.quick)
    print(summary(res))
    print(f"\n{time.perf_counter() - t:.0f} s")


if __name__ == "__main__":
    main()
