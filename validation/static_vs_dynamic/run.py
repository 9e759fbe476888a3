"""Static even split, quasi-particle theory and DEM side by side as N grows (the seed's
continuum comparison, its Eq. static and Fig. continuum).

Run:  python validation/static_vs_dynamic/run.py [--quick] [--figures DIR]

Static: a load split evenly at every node of the paper network; the middle
member carries F_i C(N, floor(N/2)) / 2^N (the seed's Eq. static, both parities)
and a side member F_i / 2^N.  Theory: the analytic pass's middle (F_middle) and
side exits.  DEM: long-branch (16-bead) networks struck at 0.44 m/s, 3d, middle
exit by the seed's measure (odd N by the regression over r), normalised by the
incident amplitude measured on the entry chain.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from granular_graph.dem import simulate
from granular_graph.dem.analysis import chain_amplitude, exit_amplitude, middle_amplitudes
from granular_graph.propagation import propagate
from granular_graph.topologies import paper_network
from granular_graph import coefficients as coef


def static_middle(n: int) -> float:
    """Seed Eq. static: N! / ((N/2)!)^2 / 2^N for even N, N! / (((N-1)/2)! ((N+1)/2)!) / 2^N for odd."""
    return math.comb(n, n // 2) / 2.0**n


def run(quick: bool = False) -> dict:
    theory_levels = list(range(1, 21))
    theory = []
    for n in theory_levels:
        res = propagate(paper_network(n), amplitude=1.0)
        mids = middle_amplitudes([n], [[row.r for row in res.exits]], [[row.amplitude for row in res.exits]],
                                 xi0_single=coef.xi0(math.radians(35.0)))
        theory.append({"levels": n, "static_middle": static_middle(n), "static_side": 2.0**-n,
                       "quasi_particle_middle": float(mids[0]), "quasi_particle_side": res.exits[0].amplitude})
    dem = []
    for n in (range(1, 5) if quick else range(1, 7)):
        G = paper_network(n, branch_beads=16)
        r = simulate(G, exit="extend", extension_beads=5)
        f_i = chain_amplitude(r, "source", "split.0.0")
        rr = [G.nodes[f"exit.{j}"]["r"] for j in range(n + 1)]
        ff = [exit_amplitude(r, f"exit.{j}") / f_i for j in range(n + 1)]
        mid = middle_amplitudes([n], [rr], [ff], xi0_single=coef.xi0(math.radians(35.0)))[0]
        dem.append({"levels": n, "middle": float(mid), "side": 0.5 * (ff[0] + ff[-1])})
    return {"theory": theory, "dem": dem}


def figures(result: dict, outdir: Path) -> list[Path]:
    from matplotlib.figure import Figure

    outdir.mkdir(parents=True, exist_ok=True)
    fig = Figure(figsize=(5.5, 4), layout="constrained")
    ax = fig.add_subplot()
    t = result["theory"]
    n = [row["levels"] for row in t]
    ax.semilogy(n, [row["static_middle"] for row in t], "g-", label="static even split, middle")
    ax.semilogy(n, [row["static_side"] for row in t], "g--", label="static even split, side")
    ax.semilogy(n, [row["quasi_particle_middle"] for row in t], "r-", label="quasi-particle, middle")
    ax.semilogy(n, [row["quasi_particle_side"] for row in t], "r--", label="quasi-particle, side")
    d = result["dem"]
    ax.semilogy([row["levels"] for row in d], [row["middle"] for row in d], "ko", label="DEM long branch, middle")
    ax.semilogy([row["levels"] for row in d], [row["side"] for row in d], "k^", label="DEM long branch, side")
    ax.set_xlabel("network level N")
    ax.set_ylabel("F / F_i")
    ax.legend(fontsize=7)
    path = outdir / "static_vs_dynamic.png"
    fig.savefig(path, dpi=120)
    return [path]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--figures", metavar="DIR")
    args = p.parse_args()
    result = run(args.quick)
    dem = {row["levels"]: row for row in result["dem"]}
    print(" N   static mid  static side  q-particle mid  q-particle side   DEM mid   DEM side")
    for row in result["theory"]:
        n = row["levels"]
        extra = f"  {dem[n]['middle']:8.4f}  {dem[n]['side']:8.4f}" if n in dem else ""
        print(f"{n:2d}   {row['static_middle']:10.4f}  {row['static_side']:11.2e}  {row['quasi_particle_middle']:14.4e}"
              f"  {row['quasi_particle_side']:15.2e}{extra}")
    if args.figures:
        for path in figures(result, Path(args.figures)):
            print(f"figure written to {path}")


def summary(result: dict) -> str:
    """Markdown table: static, quasi-particle and DEM middle/side forces per level."""
    dem = {row["levels"]: row for row in result["dem"]}
    lines = ["| N | static middle | static side | quasi-particle middle | quasi-particle side | DEM middle | DEM side |",
             "|---|---|---|---|---|---|---|"]
    for row in result["theory"]:
        n = row["levels"]
        if n > 8 and n % 4:
            continue
        d = dem.get(n)
        tail = f"{d['middle']:.4f} | {d['side']:.4f}" if d else " | "
        lines.append(f"| {n} | {row['static_middle']:.4f} | {row['static_side']:.2e} | "
                     f"{row['quasi_particle_middle']:.3e} | {row['quasi_particle_side']:.2e} | {tail} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
