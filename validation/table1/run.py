"""The seed's Table 1 from our DEM: N0 and xi0 of the long- and short-branch networks.

Run:  python validation/table1/run.py [--quick] [--mode 3d|2d] [--json FILE]

DEM as in the seed's numerical approach: 3d v-channel (VeroClear walls), steel
420C beads (D = 9.5 mm), a 0.44 m/s striker, alpha = 35 degrees, exits
extended by 5 beads, amplitudes by the seed's measure (beads 7-11 of the exit
segment: exit chain, exit bead, extension).  Fits as the seed does: N = 1
excluded; F_middle of an odd N from the regression of log F over r;
log F_middle = a - N / N0; log(F / F_middle) = -N |r| / xi0.

Long branches: 16 beads per chain, N = 1..6.  Short branches: 6 beads, N = 1..6
(the seed's experiments and short simulations stop at 4; N = 5, 6 are cheap).
``--quick``: long N = 1..4, short N = 1..4.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from granular_graph import coefficients as coef
from granular_graph.dem import simulate
from granular_graph.dem.analysis import exit_amplitude, fit_n0, fit_xi0, middle_amplitudes
from granular_graph.topologies import paper_network

# N0, xi0 as the seed prints them (its xi0 formula evaluates to 1.557, not its 1.57: the
# report prints the value computed in the run beside it).
SEED = {"theory": (2.88, 1.57), "long": (2.9, 1.4), "short": (4.7, 1.1), "experiment": (1.7, 0.9)}
ALPHA = 35.0


def network_exits(levels: int, branch_beads: int, mode: str):
    G = paper_network(levels, alpha_deg=ALPHA, branch_beads=branch_beads)
    res = simulate(G, mode=mode, exit="extend", extension_beads=5)
    r = np.array([G.nodes[f"exit.{j}"]["r"] for j in range(levels + 1)])
    f = np.array([exit_amplitude(res, f"exit.{j}") for j in range(levels + 1)])
    return r, f, res


def campaign(branch_beads: int, levels, mode: str) -> dict:
    rows = []
    for n in levels:
        t = time.perf_counter()
        r, f, res = network_exits(n, branch_beads, mode)
        rows.append({"levels": n, "r": r.tolist(), "amplitude": f.tolist(), "wall_s": time.perf_counter() - t,
                     "beads": res.model.n_beads, "steps": res.steps,
                     "energy_drift": res.max_relative_energy_drift})
    lv = [row["levels"] for row in rows]
    rr = [np.array(row["r"]) for row in rows]
    ff = [np.array(row["amplitude"]) for row in rows]
    mids = middle_amplitudes(lv, rr, ff, xi0_single=coef.xi0(math.radians(ALPHA)))
    n0, a = fit_n0(lv, mids)
    xi0 = fit_xi0(lv, rr, ff)
    return {"branch_beads": branch_beads, "rows": rows, "middle": mids.tolist(), "N0": n0,
            "F_intercept": math.exp(a), "xi0": xi0}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--mode", choices=("3d", "2d"), default="3d")
    p.add_argument("--json", metavar="FILE")
    args = p.parse_args()
    out = run(args.quick, args.mode)
    for name in ("long", "short"):
        c = out[name]
        print(f"\n{name} branches ({c['branch_beads']} beads per chain), {args.mode}:")
        for row, mid in zip(c["rows"], c["middle"]):
            amps = " ".join(f"{a:7.3f}" for a in row["amplitude"])
            print(f"  N={row['levels']}: F_middle {mid:7.3f} N | exits {amps} | {row['beads']} beads, "
                  f"{row['steps']} steps, {row['wall_s']:.1f} s, energy drift {row['energy_drift']:.1e}")
    th = out["theory"]
    print("\nTable 1 (alpha = 35 degrees)      N0      xi0")
    print(f"  theory (closed form)        {th['N0']:7.3f} {th['xi0']:7.3f}   seed: {SEED['theory'][0]} / "
          f"{SEED['theory'][1]} (its formula: {th['xi0']:.3f})")
    for name in ("long", "short"):
        c, s = out[name], SEED[name]
        print(f"  {name:5s}-branch DEM (ours)    {c['N0']:7.3f} {c['xi0']:7.3f}   seed: {s[0]} / {s[1]}  "
              f"({100 * (c['N0'] / s[0] - 1):+.1f} %, {100 * (c['xi0'] / s[1] - 1):+.1f} %)")
    print(f"  experiments (seed)                           seed: {SEED['experiment'][0]} / {SEED['experiment'][1]}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)



def summary(result: dict) -> str:
    """Markdown: the Table 1 row of our DEM beside the seed's."""
    th = result["theory"]
    lines = ["| | N0 | xi0 | seed N0 | seed xi0 |", "|---|---|---|---|---|",
             f"| theory (closed form) | {th['N0']:.3f} | {th['xi0']:.3f} | {SEED['theory'][0]} | "
             f"{SEED['theory'][1]} (its formula: {th['xi0']:.3f}) |"]
    for name in ("long", "short"):
        c, s = result[name], SEED[name]
        lines.append(f"| {name}-branch DEM, {result['mode']} ({c['branch_beads']} beads/chain, "
                     f"N = {c['rows'][0]['levels']}..{c['rows'][-1]['levels']}) | {c['N0']:.3f} "
                     f"({100 * (c['N0'] / s[0] - 1):+.1f} %) | {c['xi0']:.3f} ({100 * (c['xi0'] / s[1] - 1):+.1f} %) "
                     f"| {s[0]} | {s[1]} |")
    lines.append(f"| experiments (seed) | | | {SEED['experiment'][0]} | {SEED['experiment'][1]} |")
    return "\n".join(lines)


def run(quick: bool = False, mode: str = "3d") -> dict:
    """Both campaigns, as the report needs them."""
    levels = range(1, 5) if quick else range(1, 7)
    out = {"mode": mode, "alpha_deg": ALPHA,
           "theory": {"N0": coef.n0(math.radians(ALPHA)), "xi0": coef.xi0(math.radians(ALPHA))}}
    for name, beads in (("long", 16), ("short", 6)):
        out[name] = campaign(beads, levels, mode)
    return out


def figures(result: dict, outdir) -> list:
    from pathlib import Path

    from matplotlib.figure import Figure

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    fig = Figure(figsize=(9, 3.6), layout="constrained")
    ax1, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    for name, style in (("long", "ko"), ("short", "bs")):
        c = result[name]
        lv = [row["levels"] for row in c["rows"]]
        ax1.semilogy(lv, np.array(c["middle"]) / c["F_intercept"], style, label=f"DEM {name} (N0 = {c['N0']:.2f})")
        for row, mid in zip(c["rows"], c["middle"]):
            if row["levels"] > 1:
                y = row["levels"] * np.abs(row["r"])
                ax2.semilogy(y, np.array(row["amplitude"]) / mid, style, ms=4)
    n = np.arange(1, 7)
    ax1.semilogy(n, np.exp(-n / result["theory"]["N0"]), "r-", label=f"theory (N0 = {result['theory']['N0']:.2f})")
    y = np.linspace(0, 3, 50)
    ax2.semilogy(y, np.exp(-y / result["theory"]["xi0"]), "r-", label=f"theory (xi0 = {result['theory']['xi0']:.3f})")
    ax1.set_xlabel("N")
    ax1.set_ylabel("F_middle / fitted F_i")
    ax2.set_xlabel("y = N |r|")
    ax2.set_ylabel("F / F_middle")
    ax1.legend(fontsize=7)
    ax2.legend(fontsize=7)
    path = outdir / "table1.png"
    fig.savefig(path, dpi=120)
    return [path]


if __name__ == "__main__":
    main()
