"""The fidelity ladder: what every model level costs and how far it is from the reference.

Run:  python validation/speed_accuracy/run.py [--quick] [--figures DIR]

Scenes: the seed's paper network with short (6-bead) and long (16-bead)
branches, N = 2..6 (``--quick``: 2..4), a Y-split and a corner (35 degrees,
20-bead chains), an asymmetric split (+50 / -30 degrees) and a steel chain
turning by 20 degrees into an aluminium one, all struck at 0.44 m/s.  Levels, cheapest first:

1. ``closed form`` -- the seed's F(N, r) = F_i [T_S T_C^(1/2+r) T_M^(1/2-r)]^N
   (paper networks only);
2. ``leading pass`` -- :func:`~granular_graph.propagation.propagate`;
3. ``pass + trains`` -- the same with trailing trains (leading pulses are the
   same by design: it costs more and adds the trains);
4. ``DEM 2d verlet coarse`` -- 2d, 100 steps per contact;
5. ``DEM 3d verlet`` -- 3d, the default 1000 steps per contact;
6. ``DEM 3d rk4 fine`` -- 3d, RK4, 2000 steps per contact: the reference.

Errors are relative, per exit, of the leading amplitude (the seed's measure,
exits extended by 5 beads) and of its arrival time (from the leading peak at
the source bead); a level's wall time is summed over the scenes.  The
short-branch rows show how the analytic error grows as chains get shorter:
pulses overlap at merges.  Two analytic corrections for that overlap (unequal
pulses recombined by the collision formula, in full or weighted by their
overlap; ``overlap_probe.py``) are measured against the same reference on the
paper networks; they are not levels of the ladder unless they beat the seed's
rule.

The DEM's own cost against LAMMPS: ``python validation/benchmarks/dem_speed.py``
ends with "LAMMPS beside this DEM" when LAMMPS is installed (``pip install
'.[lammps]'``, or an ``lmp`` executable with the GRANULAR package on the PATH;
without it, one line says so).  It runs the same 2000-bead steel chain struck at
0.44 m/s in LAMMPS, 2d and 3d, at our time step for our number of steps, on one
core, and prints LAMMPS's ns per bead-step (its own "Loop time"), ours from the same
run, their ratio and the goal (>= 6x in 2d, >= 4x in 3d), and both peak forces at the
middle bead, the check that the two integrate the same equations
(``validation/benchmarks/lammps_chain.py`` gives the LAMMPS styles and why their force
is ours).
"""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
import time
from pathlib import Path

if not __package__:  # run as a script: make the validation package importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import networkx as nx
import numpy as np

from granular_graph import coefficients as coef
from granular_graph.compare import cross_validate
from granular_graph.dem import simulate
from granular_graph.materials import DEFAULT_BEAD, Bead, Material
from granular_graph.network import validate
from granular_graph.propagation import propagate
from granular_graph.topologies import add_chain, corner, paper_network, y_split
from validation.speed_accuracy import overlap_probe

LEVELS = ("closed form", "leading pass", "pass + trains", "DEM 2d verlet coarse", "DEM 3d verlet", "DEM 3d rk4 fine")
DEM_LEVELS = {
    "DEM 2d verlet coarse": {"mode": "2d", "integrator": "verlet", "safety": 100.0},
    "DEM 3d verlet": {"mode": "3d", "integrator": "verlet"},
    "DEM 3d rk4 fine": {"mode": "3d", "integrator": "rk4", "safety": 2000.0},
}
REFERENCE = "DEM 3d rk4 fine"
ALPHA = 35.0
EXTENSION_BEADS = 5  # exits extended by 5 beads: the seed's measure


ALUMINIUM = Material("aluminium", density=2700.0, youngs_modulus=70e9, poisson_ratio=0.33,
                     source="handbook values for aluminium alloys, for a mixed-material scene")


def asymmetric_split(up_deg=50.0, down_deg=30.0, n=20) -> nx.DiGraph:
    """Source -> split with branches at +up and -down degrees (an asymmetric junction)."""
    G = nx.DiGraph(bead=DEFAULT_BEAD, name=f"asymmetric split +{up_deg}/-{down_deg}")
    G.add_node("source", kind="source", pos=(0.0, 0.0))
    add_chain(G, "source", 0.0, n, "split", node="split")
    for name, a in (("exit.upper", math.radians(up_deg)), ("exit.lower", -math.radians(down_deg))):
        add_chain(G, "split", a, n, "exit", node=name)
    return validate(G)


def mixed_corner(bend_deg=20.0, n=20) -> nx.DiGraph:
    """A steel chain turning by ``bend_deg`` into a chain of aluminium beads of the same size."""
    aluminium = Bead(ALUMINIUM, DEFAULT_BEAD.diameter)
    G = nx.DiGraph(bead=DEFAULT_BEAD, name=f"steel -> aluminium corner {bend_deg}")
    G.add_node("source", kind="source", pos=(0.0, 0.0))
    add_chain(G, "source", 0.0, n, "corner", node="corner")
    add_chain(G, "corner", math.radians(bend_deg), n, "exit", node="exit", bead=aluminium, junction_bead=aluminium)
    return validate(G)


def scenes(quick: bool):
    levels = range(2, 5) if quick else range(2, 7)
    out = [(f"short N={n}", paper_network(n, alpha_deg=ALPHA, branch_beads=6)) for n in levels]
    out += [(f"long N={n}", paper_network(n, alpha_deg=ALPHA, branch_beads=16)) for n in levels]
    out += [("Y-split", y_split(ALPHA, 20, 20)), ("corner", corner(ALPHA, 20, 20)),
            ("asymmetric split", asymmetric_split()), ("mixed-material corner", mixed_corner())]
    return out


def closed_form(G, f_i):
    """The seed's F(N, r) at every exit of a paper network, None elsewhere."""
    name = G.graph.get("name", "")
    if not name.startswith("paper_network"):
        return None
    n = sum(1 for _, k in G.nodes(data="kind") if k == "exit") - 1
    a = math.radians(ALPHA)
    return {e: f_i * math.exp(n * (coef.log_split(a) + (0.5 + abs(d["r"])) * coef.log_corner(a)
                                   + (0.5 - abs(d["r"])) * coef.log_recombine(a)))
            for e, d in G.nodes(data=True) if d["kind"] == "exit"}


def dem_exits(G, **options):
    """One DEM run of ``G`` with ``options`` (of :func:`~granular_graph.dem.simulate`), exits
    extended; its cross-validation, and its leading amplitudes and arrival times by exit (the
    seed's measure)."""
    cv = cross_validate(G, dem=simulate(G, exit="extend", extension_beads=EXTENSION_BEADS, **options))
    return cv, {r["node"]: r["amplitude_dem"] for r in cv.exits}, {r["node"]: r["time_dem"] for r in cv.exits}


def timed(fn, repeat=1):
    t = time.perf_counter()
    for _ in range(repeat):
        value = fn()
    return value, (time.perf_counter() - t) / repeat


def run(quick: bool = False, only=None) -> dict:
    """The ladder on every scene (``only``: a list of scene labels), and the overlap
    corrections of ``overlap_probe.py`` against the same reference when paper networks ran."""
    simulate(corner(ALPHA, 5, 5), integrator="rk4")  # compile outside the timings
    simulate(corner(ALPHA, 5, 5), mode="2d")
    rows, paper_refs = [], {}
    for label, G in scenes(quick):
        if only is not None and label not in only:
            continue
        dem = {level: dem_exits(G, **options) for level, options in DEM_LEVELS.items()}
        ref, ref_amp, ref_time = dem[REFERENCE]
        if label.startswith(("short", "long")):
            n = sum(1 for _, k in G.nodes(data="kind") if k == "exit") - 1
            nb = 6 if label.startswith("short") else 16
            paper_refs.setdefault(nb, {})[n] = [ref_amp[f"exit.{j}"] for j in range(n + 1)]
        f_i = ref.analytic.incident[next(iter(ref.analytic.incident))][0]
        results = {}
        cf, t_cf = timed(lambda: closed_form(G, f_i), 200)
        if cf is not None:
            results["closed form"] = ({str(k): v for k, v in cf.items()}, None, t_cf)
        lead, t_lead = timed(lambda: propagate(G), 50)
        results["leading pass"] = ({str(r.node): r.amplitude for r in lead.exits},
                                   {str(r.node): r.time for r in lead.exits}, t_lead)
        trains, t_trains = timed(lambda: propagate(G, leading_only=False), 20)
        results["pass + trains"] = ({str(r.node): r.amplitude for r in trains.exits},
                                    {str(r.node): r.time for r in trains.exits}, t_trains)
        for level, (cv, amps, times) in dem.items():
            results[level] = (amps, times, cv.dem.wall_time_s)
        for level, (amps, times, wall) in results.items():
            amp_rel = {e: amps[e] / ref_amp[e] - 1 for e in ref_amp}  # signed: < 0 underestimates
            amp_err = [abs(v) for v in amp_rel.values()]
            time_err = [abs(times[e] / ref_time[e] - 1) for e in ref_time] if times else []
            rows.append({"scene": label, "level": level, "wall_s": wall, "amp_err_max": max(amp_err),
                         "amp_err_median": float(np.median(amp_err)), "amp_rel": amp_rel,
                         "time_err_max": max(time_err) if time_err else math.nan})
    overlap = {mode: overlap_probe.errors(paper_refs, mode) for mode in overlap_probe.MODES} if paper_refs else {}
    return {"rows": rows, "overlap": overlap, "t0_note": "DEM times count from the leading peak at the source bead"}


def aggregate(result: dict) -> list[dict]:
    out = []
    for level in LEVELS:
        rows = [r for r in result["rows"] if r["level"] == level]
        if not rows:
            continue
        out.append({"level": level, "wall_s": sum(r["wall_s"] for r in rows), "scenes": len(rows),
                    "amp_err_max": max(r["amp_err_max"] for r in rows),
                    "amp_err_median": float(np.median([r["amp_err_median"] for r in rows])),
                    "time_err_max": max((r["time_err_max"] for r in rows if math.isfinite(r["time_err_max"])),
                                        default=math.nan)})
    return out


def summary(result: dict) -> str:
    lines = ["| level | scenes | wall time (s, all scenes) | amplitude error: median / max | arrival time error: max |",
             "|---|---|---|---|---|"]
    for a in aggregate(result):
        lines.append(f"| {a['level']} | {a['scenes']} | {a['wall_s']:.3g} | {100 * a['amp_err_median']:.3g} % / "
                     f"{100 * a['amp_err_max']:.3g} % | {100 * a['time_err_max']:.3g} % |")
    lines += ["", "Per scene, leading pass against the reference (max over exits):", "",
              "| scene | amplitude error | time error |", "|---|---|---|"]
    for r in result["rows"]:
        if r["level"] == "leading pass":
            lines.append(f"| {r['scene']} | {100 * r['amp_err_max']:.1f} % | {100 * r['time_err_max']:.2f} % |")
    lines += overlap_summary(result)
    text = guide(result)
    return "\n".join(lines + (["", text] if text else []))


def overlap_summary(result: dict) -> list[str]:
    """Markdown lines: the overlap corrections against the reference, and what they show."""
    ov = result.get("overlap")
    if not ov:
        return []
    names = {6: "short branches", 16: "long branches"}
    nbs = sorted(ov["seed"])
    lines = ["", "Merge rules for overlapping pulses (``overlap_probe.py``, the lattice with two pulses per "
             "chain), paper networks against the reference:", "",
             "| merge rule | " + " | ".join(f"{names.get(nb, f'{nb} beads')}: median / max" for nb in nbs) + " |",
             "|---|" + "---|" * len(nbs)]
    for mode, by_nb in ov.items():
        lines.append(f"| {mode} | " + " | ".join(f"{100 * by_nb[nb]['median']:.3g} % / {100 * by_nb[nb]['max']:.3g} %"
                                                  for nb in nbs) + " |")
    seed_max = max(ov["seed"][nb]["max"] for nb in nbs)
    others = [m for m in ov if m != "seed"]
    better = [m for m in others if max(ov[m][nb]["max"] for nb in nbs) < seed_max]
    if better:
        verdict = f"{' and '.join(better)} improve{'s' if len(better) == 1 else ''} on the worst exit of the seed's rule"
    else:
        verdict = "Every correction makes the worst exit worse than the seed's rule"
    lines += ["", f"{verdict} ({100 * seed_max:.3g} %): "
                  + ("a candidate level." if better else "none is a level of the ladder.")]
    return lines


def _duration(seconds: float) -> str:
    """A wall time in the unit that reads best, to two significant digits."""
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6)):
        if seconds >= scale or unit == "us":
            value = seconds / scale
            return f"{value:.0f} {unit}" if value >= 10 else f"{value:.2g} {unit}"


def guide(result: dict) -> str:
    """'Which level to use when', with every number from this run's rows ("" when the run
    lacks the scenes it quotes: a partial run, ``only=...``)."""
    rows = {(r["scene"], r["level"]): r for r in result["rows"]}
    lead = [r for r in result["rows"] if r["level"] == "leading pass"]
    labels = {r["scene"] for r in lead}
    levels = {r["level"] for r in result["rows"]}
    if not ({"Y-split", "corner"} <= labels and set(DEM_LEVELS) <= levels
            and any(x.startswith("long") for x in labels) and any(x.startswith("short") for x in labels)):
        return ""
    agg = {a["level"]: a for a in aggregate(result)}

    def pct(x):
        return f"{100 * x:.2g} %"

    def worst(prefix):
        row = max((r for r in lead if r["scene"].startswith(prefix)), key=lambda r: r["amp_err_max"])
        n = int(row["scene"].split("=")[1])
        side = {"exit.0", f"exit.{n}"}
        exit_, rel = max(row["amp_rel"].items(), key=lambda kv: abs(kv[1]))
        return row, n, side, exit_, rel

    long_row, n_long, side, _, _ = worst("long")
    long_side = max(abs(v) for e, v in long_row["amp_rel"].items() if e in side)
    long_inner = max(abs(v) for e, v in long_row["amp_rel"].items() if e not in side)
    short_row, n_short, side, short_exit, short_rel = worst("short")
    corner_rel = rows["corner", "leading pass"]["amp_rel"]["exit"]
    coarse, verlet, ref = agg["DEM 2d verlet coarse"], agg["DEM 3d verlet"], agg[REFERENCE]
    per_design = [r["wall_s"] for r in lead]
    bullets = [
        f"**Screening thousands of designs**: the leading pass (or its closed form), "
        f"{_duration(min(per_design))} to {_duration(max(per_design))} a design.  Against the DEM it is within "
        f"{pct(rows['Y-split', 'leading pass']['amp_err_max'])} on a split, {pct(abs(corner_rel))} through a corner "
        f"(the DEM's corner bead, backed by a soft wall, transmits {'less' if corner_rel > 0 else 'more'} than T_C), "
        f"and the error compounds with the corners on a path: up to {pct(long_side)} at the side exits of a "
        f"long-branch N = {n_long} network, {pct(long_inner)} at its inner exits.  Rank designs with it; do not "
        f"quote its amplitudes to better than that.",
        f"**Short chains (6 beads)**: trailing pulses catch up with leading ones at merges; the analytic levels "
        f"then {'underestimate' if short_rel < 0 else 'overestimate'} {'a side' if short_exit in side else 'an inner'} "
        f"exit by up to {pct(abs(short_rel))} at N = {n_short}.  Run a DEM.",
        "**Trailing trains**: the pass with trains tells *when* later pulses arrive; it does not change the "
        "leading pulse.",
        f"**A few candidate designs**: the DEM in 2d with a coarse step "
        f"({DEM_LEVELS['DEM 2d verlet coarse']['safety']:.0f} steps per contact) is within "
        f"{pct(coarse['amp_err_max'])} of the 3d reference at 1/{ref['wall_s'] / coarse['wall_s']:.0f} of its cost; "
        f"3d Verlet at the default step is within {verlet['amp_err_max']:.1g} of it at "
        f"1/{ref['wall_s'] / verlet['wall_s']:.0f} of the cost; RK4 at a fine step when you need the last digits.",
    ]
    return "Which level to use when (every number from the runs above):\n\n" + "\n".join(
        textwrap.fill(b, width=92, initial_indent="- ", subsequent_indent="  ") for b in bullets)


def figures(result: dict, outdir: Path) -> list[Path]:
    from matplotlib.figure import Figure

    outdir.mkdir(parents=True, exist_ok=True)
    fig = Figure(figsize=(5.5, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for k, a in enumerate(aggregate(result)):
        if a["level"] == "DEM 3d rk4 fine":
            continue
        ax.loglog(a["wall_s"], max(a["amp_err_max"], 1e-6), "o")
        ax.annotate(a["level"], (a["wall_s"], max(a["amp_err_max"], 1e-6)), fontsize=7,
                    xytext=(4, 4 - 12 * (k % 2)), textcoords="offset points")  # alternate: close levels
    ax.set_xlabel("wall time over all scenes (s)")
    ax.set_ylabel("max relative amplitude error vs DEM 3d RK4 fine")
    ax.set_title("speed / accuracy (Pareto)")
    path = outdir / "speed_accuracy.png"
    fig.savefig(path, dpi=120)
    return [path]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--figures", metavar="DIR")
    args = p.parse_args()
    result = run(args.quick)
    print(summary(result))
    if args.figures:
        for path in figures(result, Path(args.figures)):
            print(f"figure written to {path}")


if __name__ == "__main__":
    main()
