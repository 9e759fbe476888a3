"""DEM at scale: the cost of the path from a graph to a running DEM, against bead count.

Run:  python validation/benchmarks/dem_scale.py [--max-beads 1e6] [--run] [--run-max-beads N] [--figure PATH]

For honeycombs of about 1e3, 1e4, 1e5, 1e6 beads in 2d (up to ``--max-beads``), each in a
fresh process (so its peak RSS is its own), this times every stage before the kernel runs:

* ``graph``: building the scene, ``honeycomb(rows, 24, excite="all", lead_beads=20)`` (layout,
  :func:`~granular_graph.orient.orient` and its :func:`~granular_graph.network.validate`);
* ``validate``: :func:`~granular_graph.network.validate` again, alone;
* ``build_model``: :func:`~granular_graph.dem.geometry.build_model` (``mode="2d"``; it validates too);
* ``setup``: what :func:`~granular_graph.dem.simulate` does after ``build_model`` and before the
  kernel's first step (its own estimate, the time step, the probes, the
  :class:`~granular_graph.dem.stepper.Stepper`): a one-step run's time less ``build_model`` and the step;

and counts the memory: the bytes of the :class:`~granular_graph.dem.geometry.DemModel`'s arrays and
of the Stepper's own bundles, its blocks and the kernel's half-kick factors (arrays shared with the model
counted once), per bead -- ``(zeros)``: of the
model's bytes, the zero rows of its calloc'd arrays (``np.zeros``, written only where non-zero: initial
displacements and velocities, the damping constants of an elastic law), which take no memory; ``in use``: the
model less those, plus the stepper, what a run holds (the target's figure) -- and the peak RSS
(``resource.getrusage``) of the process, the graph included.  Times are ``time.perf_counter`` wall times (single core), with
the process times (``time.process_time``) beside them in the JSON rows and the table (``cpu``): on a
loaded machine the wall times of one size can vary twofold.

The honeycombs are wide and shallow: 24 columns (a source-to-exit path of ~380 beads), every left
terminal struck together, 6-bead branches and links, 20-bead lead chains; the width (rows) sets the
size.  ``--run`` also runs each size up to ``--run-max-beads`` (default 1e5) to its exits,
``simulate(G, mode="2d", max_bead_steps=None, probes="exits")``, and prints its wall time and the
ratio of the build (graph + build_model + setup) to the run.  The figure (``docs/figures/dem_scale.png``)
shows every stage's process time against bead count on log-log axes with a slope-1 (linear) guide.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

COLS = 24
LEAD = 20
SIZES = (1e3, 1e4, 1e5, 1e6)
STAGES = ("graph", "validate", "build_model", "setup")


def rows_for(beads: float) -> int:
    """Rows of the 24-column honeycomb closest to ``beads`` beads (its count is linear in the rows)."""
    from granular_graph.topologies import honeycomb

    def count(r):
        G = honeycomb(r, COLS, excite="all", lead_beads=LEAD)
        return G.number_of_nodes() + sum(n for _, _, n in G.edges(data="n_beads"))

    a, b = count(3), count(5)
    return max(1, round(3 + (beads - a) * 2 / (b - a)))


def scene(rows: int):
    from granular_graph.topologies import honeycomb

    return honeycomb(rows, COLS, excite="all", lead_beads=LEAD)


CALLOC = ("disp", "vel", "contact_g", "wall_g", "channel_g")
"""The model's arrays made by ``np.zeros`` (calloc) and written only where non-zero."""


def _zero_rows(a: np.ndarray) -> int:
    """Bytes of the all-zero rows of ``a``: pages of a calloc'd array that nothing wrote take no memory."""
    if not a.size:
        return 0
    nonzero = np.any(a.reshape(len(a), -1) != 0.0, axis=1)
    return int((len(a) - nonzero.sum()) * a.nbytes // len(a))


def _nbytes(arrays, seen: set) -> int:
    total = 0
    for a in arrays:
        if isinstance(a, np.ndarray) and a.size:
            base = a if a.base is None else a.base
            if id(base) not in seen:
                seen.add(id(base))
                total += base.nbytes
    return total


def memory(model, stepper) -> dict:
    """Bytes of the model's arrays and of the stepper's bundles (shared arrays once), and their lists."""
    seen: set = set()
    fields = {k: getattr(model, k) for k in model.__dataclass_fields__}
    arrays = {k: v for k, v in fields.items() if isinstance(v, np.ndarray)}
    arrays["beads.index"] = model.beads.index
    arrays["chain_beads.start"] = model.chain_beads.start
    model_bytes = _nbytes(arrays.values(), seen)
    zero = sum(_zero_rows(arrays[k]) for k in CALLOC if k in arrays)
    node_bytes = sys.getsizeof(model.node_bead) + len(model.node_bead) * 32  # dict + a small int a node
    bundles = {name: getattr(stepper, name) for name in ("beads", "contacts", "walls", "channels", "trackers",
                                                         "records", "blocks")}
    stepper_bytes = {name: _nbytes(b, seen) for name, b in bundles.items()}
    # velocity Verlet's half-kick factor per component, which the kernel allocates for the run
    stepper_bytes["kernel"] = stepper.beads.disp.nbytes if stepper.integrator == "verlet" else 0
    listing = {k: (str(v.dtype), list(v.shape)) for k, v in arrays.items()}
    for name, b in bundles.items():
        for f, v in zip(b._fields, b):
            if isinstance(v, np.ndarray):
                listing[f"{name}.{f}"] = (str(v.dtype), list(v.shape))
    return {"model": model_bytes + node_bytes, "zero": zero, "stepper": stepper_bytes, "arrays": listing,
            "resident": model_bytes + node_bytes - zero + sum(stepper_bytes.values())}


def _rss() -> int | None:
    """Resident memory of this process now (bytes; Linux's /proc, else None)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None


def measure(rows: int, run: bool) -> dict:
    """One size, in this process."""
    from granular_graph.dem import Stepper, build_model, simulate
    from granular_graph.network import validate

    simulate(scene(1), mode="2d", t_end=1e-8, energy_samples=1)  # compile / load the kernels first
    out = {"rows": rows, "cols": COLS, "base_rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
           "rss_start": _rss()}  # the OS's figures mean something in a fresh process (main() runs one a size)
    t, c = time.perf_counter(), time.process_time()
    G = scene(rows)
    out["rss_graph"] = _rss()  # the process with its graph, before any model
    out["graph"], out["graph_cpu"] = time.perf_counter() - t, time.process_time() - c
    out["beads"] = G.number_of_nodes() + sum(n for _, _, n in G.edges(data="n_beads"))
    out["junctions"], out["chains"] = G.number_of_nodes(), G.number_of_edges()
    t, c = time.perf_counter(), time.process_time()
    validate(G)
    out["validate"], out["validate_cpu"] = time.perf_counter() - t, time.process_time() - c
    t, c = time.perf_counter(), time.process_time()
    model = build_model(G, mode="2d")
    out["build_model"], out["build_model_cpu"] = time.perf_counter() - t, time.process_time() - c
    out["model_beads"] = model.n_beads
    del model
    captured = {}
    sim_module = sys.modules["granular_graph.dem.simulate"]

    class Probe(Stepper):  # the stepper simulate makes, kept to count its bundles, and when it is ready
        def __init__(self, *args, **kw):
            super().__init__(*args, **kw)
            captured["stepper"], captured["ready"] = self, (time.perf_counter(), time.process_time())
            captured["rss"] = _rss()  # the model and its stepper, before the run's result arrays exist

    def timed_build(*args, **kw):
        m = build_model(*args, **kw)
        captured["built"] = (time.perf_counter(), time.process_time())
        return m

    sim_module.Stepper, sim_module.build_model = Probe, timed_build
    try:
        res = simulate(G, mode="2d", t_end=1e-8, max_bead_steps=None, energy_samples=1)
    finally:
        sim_module.Stepper, sim_module.build_model = Stepper, build_model
    out["setup"] = captured["ready"][0] - captured["built"][0]
    out["setup_cpu"] = captured["ready"][1] - captured["built"][1]
    out["rss_run"] = captured["rss"]
    mem = memory(res.model, captured["stepper"])
    out["model_bytes"], out["stepper_bytes"], out["arrays"] = mem["model"], mem["stepper"], mem["arrays"]
    out["zero_bytes"], out["resident_bytes"] = mem["zero"], mem["resident"]
    out["contacts"] = int(len(res.model.contact_i))
    del res, captured
    out["peak_rss"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    if run:
        estimates = []
        t = time.perf_counter()
        r = simulate(G, mode="2d", max_bead_steps=None, probes="exits", until="exits", on_estimate=estimates.append)
        out["run_total"] = time.perf_counter() - t
        out["run_wall"] = r.wall_time_s
        out["run_steps"] = r.steps
        out["run_estimate_s"] = estimates[0].seconds
        table = r.exits_table()
        out["exits"], out["exits_reached"] = len(table), sum(row["amplitude"] is not None for row in table)
        out["peak_rss"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return out


def figure(rows: list, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    beads = np.array([r["beads"] for r in rows], dtype=float)
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for stage, marker in zip(STAGES, "osD^"):
        ax.loglog(beads, [max(r[stage + "_cpu"], 1e-4) for r in rows], marker=marker, label=stage)
    ran = [r for r in rows if "run_wall" in r]
    if ran:
        ax.loglog([r["beads"] for r in ran], [r["run_wall"] for r in ran], "k*-", label="run to the exits (kernel, wall)")
    ref = max(r["graph_cpu"] + r["build_model_cpu"] + r["setup_cpu"] for r in rows if r["beads"] == beads.max())
    ax.loglog(beads, ref * beads / beads.max(), "k:", label="slope 1 (linear)")
    ax.set_xlabel("beads")
    ax.set_ylabel("process time (s)")
    ax.set_title("2d honeycombs, 24 columns: cost of each stage")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--max-beads", type=float, default=1e6, help="largest size (default 1e6)")
    p.add_argument("--run", action="store_true", help="also run the sizes up to --run-max-beads to their exits")
    p.add_argument("--run-max-beads", type=float, default=1e5, help="largest size --run runs (default 1e5)")
    p.add_argument("--figure", default=os.path.join(os.path.dirname(__file__), "..", "..", "docs", "figures",
                                                     "dem_scale.png"))
    p.add_argument("--json", help="also write the rows to this JSON file")
    p.add_argument("--one", type=int, help=argparse.SUPPRESS)  # rows: measure one size in this process
    p.add_argument("--one-run", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.one is not None:
        print(json.dumps(measure(args.one, args.one_run)))
        return
    rows = []
    print("stage times: wall s (cpu s)")
    print(f"{'beads':>9} {'chains':>7} {'graph s':>14} {'validate s':>14} {'build_model s':>14} {'setup s':>14} "
          f"{'model B/bead':>12} {'(zeros)':>7} {'stepper B/bead':>14} {'in use B/bead':>13} {'peak RSS MB':>11}"
          + (f" {'run s':>9} {'build/run':>9}" if args.run else ""))
    for size in (s for s in SIZES if s <= args.max_beads):
        r_ = rows_for(size)
        cmd = [sys.executable, __file__, "--one", str(r_)] + (["--one-run"] if args.run and size <= args.run_max_beads
                                                                else [])
        out = subprocess.run(cmd, capture_output=True, text=True, check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        rows.append(r)
        n = r["model_beads"]
        line = (f"{r['beads']:>9,} {r['chains']:>7,} "
                + " ".join(f"{r[k]:>6.3f} ({r[k + '_cpu']:>5.3f})" for k in STAGES)
                + f" {r['model_bytes'] / n:>12.0f} {r['zero_bytes'] / n:>7.0f} "
                f"{sum(r['stepper_bytes'].values()) / n:>14.0f} {r['resident_bytes'] / n:>13.0f} "
                f"{r['peak_rss'] / 1e6:>11.0f}")
        if "run_wall" in r:
            build = r["graph"] + r["build_model"] + r["setup"]
            line += f" {r['run_wall']:>9.1f} {build / r['run_wall']:>9.3f}"
        print(line, flush=True)
    big = rows[-1]
    print(f"\nbytes per bead at {big['beads']:,} beads ({big['contacts'] / big['model_beads']:.3f} contacts a bead): "
          f"model {big['model_bytes'] / big['model_beads']:.0f}, stepper "
          + ", ".join(f"{k} {v / big['model_beads']:.0f}" for k, v in big["stepper_bytes"].items())
          + f"; in use (the model less its zero rows, and the stepper) {big['resident_bytes'] / big['model_beads']:.0f}"
          f" (target <= 300)")
    print(f"peak RSS {big['peak_rss'] / 1e6:.0f} MB, of which {big['base_rss'] / 1e6:.0f} MB before the graph "
          f"(Python, numpy, numba): {(big['peak_rss'] - big['base_rss']) / big['beads']:.0f} B a bead at the peak")
    if big.get("rss_graph") and big.get("rss_run") and big.get("rss_start"):
        print(f"resident memory: {(big['rss_graph'] - big['rss_start']) / big['model_beads']:.0f} B a bead for the "
              f"networkx graph; the model and its stepper add {(big['rss_run'] - big['rss_graph']) / big['model_beads']:.0f}"
              f" B a bead (measured by the OS; counted from the arrays: {big['resident_bytes'] / big['model_beads']:.0f})")
    print("arrays (dtype, shape):")
    for k, (dtype, shape) in big["arrays"].items():
        print(f"  {k:28s} {dtype:8s} {shape}")
    figure(rows, args.figure)
    print(f"figure: {os.path.normpath(args.figure)}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
