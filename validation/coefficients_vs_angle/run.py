"""T_S, T_C, T_M from single-junction DEM runs, and T^E_middle, T^E_side from network fits,
against the quasi-particle theory, for alpha = 30..45 degrees (the seed's Figs. newcoeff, TE).

Run:  python validation/coefficients_vs_angle/run.py [--quick] [--figures DIR]

Single junctions: 24-bead chains, an injected 40 N ideal wave, 3d; a coefficient
is the seed's segment measure downstream over upstream.  Energy coefficients:
long-branch (16-bead) networks N = 1..6 (``--quick``: 1..4) struck at 0.44 m/s,
N0 fitted on the middle exit and on a side exit (N = 1 excluded), then
T^E = exp(-5 / (3 N0)) as in the seed.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from granular_graph import coefficients as coef
from granular_graph.dem import simulate
from granular_graph.dem.analysis import chain_amplitude, exit_amplitude, fit_n0, middle_amplitudes
from granular_graph.topologies import corner, paper_network, y_merge, y_split


def junction(G, upstream, downstream, **kw):
    r = simulate(G, source="inject", amplitude=40.0, safety=300, **kw)
    return chain_amplitude(r, *downstream) / chain_amplitude(r, *upstream)


def energy_coefficients(alpha_deg: float, levels) -> tuple[float, float]:
    lv, rr, ff, side = [], [], [], []
    for n in levels:
        G = paper_network(n, alpha_deg=alpha_deg, branch_beads=16)
        res = simulate(G, exit="extend", extension_beads=5)
        r = np.array([G.nodes[f"exit.{j}"]["r"] for j in range(n + 1)])
        f = np.array([exit_amplitude(res, f"exit.{j}") for j in range(n + 1)])
        lv.append(n), rr.append(r), ff.append(f), side.append(0.5 * (f[0] + f[-1]))
    xi = coef.xi0(math.radians(alpha_deg))
    n0_mid, _ = fit_n0(lv, middle_amplitudes(lv, rr, ff, xi0_single=xi))
    n0_side, _ = fit_n0(lv, side)
    return math.exp(-5.0 / (3.0 * n0_mid)), math.exp(-5.0 / (3.0 * n0_side))


def run(quick: bool = False) -> dict:
    angles = [30.0, 35.0, 40.0, 45.0]
    levels = range(1, 5) if quick else range(1, 7)
    rows = []
    for a in angles:
        rad = math.radians(a)
        row = {
            "alpha_deg": a,
            "T_S": junction(y_split(a, 24, 24), ("source", "split"), ("split", "exit.upper")),
            "T_C": junction(corner(a, 24, 24), ("source", "corner"), ("corner", "exit")),
            "T_M": junction(y_merge(a, 24, 24), ("source.upper", "merge"), ("merge", "exit")),
            "T_S_theory": coef.split(rad), "T_C_theory": coef.corner(rad), "T_M_theory": coef.recombine(rad),
            "TE_middle_theory": coef.te_middle(rad), "TE_side_theory": coef.te_side(rad),
        }
        row["TE_middle"], row["TE_side"] = energy_coefficients(a, levels)
        rows.append(row)
    return {"rows": rows, "levels": list(levels)}


def figures(result: dict, outdir: Path) -> list[Path]:
    from matplotlib.figure import Figure

    outdir.mkdir(parents=True, exist_ok=True)
    rows = result["rows"]
    a = np.array([r["alpha_deg"] for r in rows])
    grid = np.linspace(30.0, 45.0, 121)
    paths = []
    fig = Figure(figsize=(9, 3.6), layout="constrained")
    for k, (key, fn) in enumerate((("T_S", coef.split), ("T_C", coef.corner), ("T_M", coef.recombine))):
        ax = fig.add_subplot(1, 3, k + 1)
        ax.plot(grid, fn(np.radians(grid)), "r-", label="quasi-particle theory")
        ax.plot(a, [r[key] for r in rows], "ko", label="DEM (3d)")
        ax.set_xlabel("alpha (degrees)")
        ax.set_title(key)
    fig.axes[0].legend(fontsize=7)
    paths.append(outdir / "coefficients_vs_angle.png")
    fig.savefig(paths[-1], dpi=120)
    fig = Figure(figsize=(4.5, 3.6), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(grid, coef.te_middle(np.radians(grid)), "r-", label="theory, middle")
    ax.plot(grid, coef.te_side(np.radians(grid)), "b-", label="theory, side")
    ax.plot(a, [r["TE_middle"] for r in rows], "ro", mfc="none", label="DEM long branch, middle")
    ax.plot(a, [r["TE_side"] for r in rows], "bo", mfc="none", label="DEM long branch, side")
    ax.set_xlabel("alpha (degrees)")
    ax.set_ylabel("T^E")
    ax.legend(fontsize=7)
    paths.append(outdir / "energy_coefficients.png")
    fig.savefig(paths[-1], dpi=120)
    return paths


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--figures", metavar="DIR")
    args = p.parse_args()
    result = run(args.quick)
    print("alpha   T_S dem/theory        T_C dem/theory        T_M dem/theory      TE_mid dem/theory  TE_side dem/theory")
    for r in result["rows"]:
        cells = []
        for key in ("T_S", "T_C", "T_M", "TE_middle", "TE_side"):
            d, t = r[key], r[f"{key}_theory"]
            cells.append(f"{d:.4f}/{t:.4f} ({100 * (d / t - 1):+5.1f}%)")
        print(f"{r['alpha_deg']:5.1f}  " + "  ".join(cells))
    worst = {k: max(abs(r[k] / r[f"{k}_theory"] - 1) for r in result["rows"] if r["alpha_deg"] > 30.0)
             for k in ("T_S", "T_C", "T_M")}
    print("worst deviation above 30 degrees: " + ", ".join(f"{k} {100 * v:.2f} %" for k, v in worst.items()))
    if args.figures:
        for path in figures(result, Path(args.figures)):
            print(f"figure written to {path}")


def summary(result: dict) -> str:
    """Markdown table of DEM against theory at every angle."""
    keys = ("T_S", "T_C", "T_M", "TE_middle", "TE_side")
    lines = ["| alpha | " + " | ".join(f"{k} DEM / theory" for k in keys) + " |",
             "|---|" + "---|" * len(keys)]
    for r in result["rows"]:
        cells = [f"{r[k]:.4f} / {r[f'{k}_theory']:.4f} ({100 * (r[k] / r[f'{k}_theory'] - 1):+.1f} %)" for k in keys]
        lines.append(f"| {r['alpha_deg']:.0f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
