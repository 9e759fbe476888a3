"""Force-time profiles at every exit of the short-branch networks N = 1..4 (the seed's
Fig. numexpprofile, middle and right panels).

Run:  python validation/exit_profiles/run.py [--quick] [--figures DIR]

DEM, 3d, 0.44 m/s striker, 35 degrees, 6-bead chains, exits extended by 5
beads; the particle force of every exit bead is recorded over time.  As in the
seed, each network's profiles are normalised by the leading amplitude of its
reference exit (the largest, starred in the seed's figure: the middle one for
even N), offset by 1 per exit, and the leading-pulse amplitudes along r are
listed next to the quasi-particle prediction.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from granular_graph.dem import simulate
from granular_graph.dem.analysis import exit_amplitude, pulse_train
from granular_graph.propagation import propagate
from granular_graph.topologies import paper_network


def run(quick: bool = False) -> dict:
    out = []
    for n in (range(1, 3) if quick else range(1, 5)):
        G = paper_network(n, branch_beads=6)
        theory = propagate(G)
        # long enough for the trailing trains, not only the leading pulses
        res = simulate(G, exit="extend", extension_beads=5, probes="exits",
                       t_end=1.6 * max(row.time for row in theory.exits))
        exits = [f"exit.{j}" for j in range(n + 1)]
        lead = np.array([exit_amplitude(res, e) for e in exits])
        ref = lead.max()
        th = np.array([theory.exit(e).amplitude for e in exits])
        trains = []
        for k, e in enumerate(exits):
            f = res.probe_force[:, list(res.probe_beads).index(res.model.node_bead[e])]
            peaks, times = pulse_train(res.probe_t, f, 0.1 * lead[k])
            trains.append({"peaks": peaks.tolist(), "times": times.tolist()})
        out.append({
            "levels": n,
            "r": [G.nodes[e]["r"] for e in exits],
            "leading_normalised": (lead / ref).tolist(),
            "theory_normalised": (th / th.max()).tolist(),
            "trains": trains,
            "t": res.probe_t.tolist(),
            "profiles": (res.probe_force / ref).T.tolist(),
        })
    return {"networks": out}


def figures(result: dict, outdir: Path) -> list[Path]:
    from matplotlib.figure import Figure

    outdir.mkdir(parents=True, exist_ok=True)
    nets = result["networks"]
    fig = Figure(figsize=(10, 2.6 * len(nets)), layout="constrained")
    for k, net in enumerate(nets):
        ax = fig.add_subplot(len(nets), 2, 2 * k + 1)
        t = np.array(net["t"]) * 1e6
        for j, prof in enumerate(net["profiles"]):
            ax.plot(t, np.array(prof) + j, "k-", lw=0.8)
        ax.set_ylabel(f"N = {net['levels']}: F / F*max + offset")
        ax.set_xlabel("time since impact (us)")
        ax2 = fig.add_subplot(len(nets), 2, 2 * k + 2)
        ax2.semilogy(net["r"], net["leading_normalised"], "ks", label="DEM (short branches)")
        ax2.semilogy(net["r"], net["theory_normalised"], "r.-", label="quasi-particle")
        ax2.set_xlabel("r")
        ax2.legend(fontsize=7)
    path = outdir / "exit_profiles.png"
    fig.savefig(path, dpi=110)
    return [path]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--figures", metavar="DIR")
    args = p.parse_args()
    result = run(args.quick)
    for net in result["networks"]:
        print(f"N = {net['levels']}: leading amplitudes / F*max along r (DEM | quasi-particle)")
        for r, d, t, train in zip(net["r"], net["leading_normalised"], net["theory_normalised"], net["trains"]):
            print(f"   r = {r:+.3f}: {d:.3f} | {t:.3f}   pulses at the exit: {len(train['peaks'])}")
    if args.figures:
        for path in figures(result, Path(args.figures)):
            print(f"figure written to {path}")


def summary(result: dict) -> str:
    """Markdown: leading amplitudes along r, DEM against the quasi-particle pass."""
    lines = ["| N | r | DEM F / F*max | quasi-particle | pulses at the exit |", "|---|---|---|---|---|"]
    for net in result["networks"]:
        for r, d, t, train in zip(net["r"], net["leading_normalised"], net["theory_normalised"], net["trains"]):
            if r >= 0:
                lines.append(f"| {net['levels']} | {r:+.3f} | {d:.3f} | {t:.3f} | {len(train['peaks'])} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
