"""Beyond the seed's network: the theory and calibrated levels against the DEM on every class.

Run:  python validation/beyond_seed/run.py [--quick]   (levels.py per case; lineage.py for the diagnosis)

The DEM is the reference (it agrees with LAMMPS to 1e-4 on splits, 3-way splits and material
interfaces): 3d at the default 0.44 m/s striker for networks, 2d with extended exits for single
junctions.  Errors are ``analytic / DEM - 1`` of the seed's leading-pulse amplitude at every exit
above 2 % of the scene's largest.  The calibrated level builds its junction library from scratch in
a temporary directory, with the reference's DEM settings, so its cost below includes every DEM
run the library needed.

**Diagnosis** (``lineage.py``: the leading pulse chain by chain, and per junction the pass's
ratio out/in over the DEM's, so upstream errors cancel).  Where the theory parts from the DEM:

* *Unequal pulses meeting at a merge* dominate lenses and plane excitation.  The seed's rule
  passes the first alone through a corner; the DEM combines them.  Focusing lens, 4 sources: at
  the first merge (pulses 38.8 and 32.1 N, 0.06 pulse durations apart) the pass is 44 % low;
  plane-excited honeycombs: 44-47 % low at the first merge.  Partly overlapping pulses (ratio
  0.58, 0.26-0.33 pulse durations apart) are 11-16 % low (point-excited honeycombs, lenses).
* *The pulse leaving such a merge is broad*: it grows by up to a quarter over the next ~15
  beads (32 -> 40 N for a 0.58 ratio, 0.33 durations apart), so on a short link the next
  junction sees more than the link shows (the split after it: 9 % off when fed the link's
  amplitude).  The calibrated merges carry the settled amplitude and report the seen one.
* *Corners*: the DEM's backed corner transmits 3.5-4 % less than T_C from 35 to 55 degrees
  (compounded over the six corners of an N = 6 path: +21 %), agrees at 60, and redirects far more
  beyond (38 % at 70, 90 % at 85 degrees).  Merges at 30 degrees: the theory's T_M is 24 % high.
* *k-way splits*: the side branches of a 3-way split get 10 % (60 degrees) to 20 % (70) less
  than the theory, the middle 5 % more.  *Impedance mismatch*: steel into PTFE, aluminium, glass,
  6-7 % (brass, of nearly steel's impedance, 0.1 %).
* *Reflections* (paper networks at 45-55 degrees and N >= 4): where a merge's two pulses arrive
  far apart, the first one's reflection runs back up the other chain (at 55 degrees it carries
  0.54 of the first pulse), and reflections reach junctions upstream that the forward pass has
  long left.  At N = 4, 55 degrees, 16-bead, the probes show the outer split split.3.3 sending
  its forward 1.15 N pulse into both branches and, about 160 us later, a second one of 2.1 N,
  which no forward path carries.  The DEM's leading-pulse measure takes the peak of a bead's
  first pulse above threshold until its force falls back below it, so the two close pulses read
  as one of the larger's amplitude: exit 0 gets DEM 1.04 N, pass 0.53 N (N = 6, 55 degrees, 6-bead,
  exit 0: DEM 1.29 N, pass 0.06 N).  Neither level models backward pulses; both flag them.
* *Chains of offset merges* (plane-excited 5 x 6 honeycomb, N = 6 paper network at 30
  degrees): a merge fed by the broad pulse of an earlier offset merge responds as if the pulses
  were closer than the surfaces (measured with settled pulses) say -- 25-36 % low locally.

The model that follows: per junction, DEM-measured coefficients (fan-outs) and response surfaces
over (F_b / (F_a + F_b), Delta t / tau) per merge geometry and order of arrival
(:mod:`granular_graph.calibration`), carried by the same engine; flags with the measured error
where a scene leaves the envelope (:mod:`granular_graph.envelope`).
"""

from __future__ import annotations

import sys
from pathlib import Path

if not __package__:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import tempfile  # noqa: E402

from validation.beyond_seed import levels, ranking  # noqa: E402


def run(quick: bool = False) -> dict:
    cache = tempfile.mkdtemp(prefix="gg-junctions-")  # built from nothing: its cost is measured
    out = levels.run(quick=quick, cache=cache, out=lambda *a, **k: None)
    out["ranking"] = ranking.run(cache=cache, out=lambda *a, **k: None, quick=quick)
    return out


def figures(result: dict, outdir: Path) -> list:
    return []


def summary(result: dict) -> str:
    lines = ["| class | theory median | theory max | calibrated median | calibrated max | exits |",
             "|---|---|---|---|---|---|"]
    classes = sorted({cls for cls, _ in result["summary"]}, key=list(dict.fromkeys(c for c, _ in result["summary"])).index)
    for cls in classes:
        t, c = result["summary"][cls, "theory"], result["summary"][cls, "calibrated"]
        lines.append(f"| {cls} | {t[0]:.1%} | {t[1]:.1%} | {c[0]:.1%} | {c[1]:.1%} | {t[2]} |")
    lines.append("")
    lines.append("Worst exit per case (analytic / DEM - 1):")
    lines.append("")
    lines.append("| case | theory | calibrated |")
    lines.append("|---|---|---|")
    by = {}
    for label, _, level, worst in result["rows"]:
        by.setdefault(label, {})[level] = worst
    for label, w in by.items():
        lines.append(f"| {label} | {w['theory']:+.1%} | {w['calibrated']:+.1%} |")
    f = result["flags"]
    lines.append("")
    for level in ("theory", "calibrated"):
        x = f[level]
        missed = f": {'; '.join(x['missed_exits'])}" if x.get("missed_exits") else ""
        lines.append(f"Flags, {level}: of {x['exits']} exits, {x['flagged']} flagged; {x['missed']} have an error "
                     f"above 10 % and above their stated expected error (missed{missed}); {x['false_alarm']} are "
                     "flagged with an error below 5 % (false alarms).")
    rk = result.get("ranking")
    if rk:
        lines.append("")
        lines.append(f"Ranking ({len(rk['labels'])} paper-network designs, `ranking.py`): Spearman rank correlation "
                     "with the DEM, and the regret of each level's pick (the DEM value of the design it ranks best "
                     "against the DEM's best; max and middle amplitudes minimised, exit_spread maximised):")
        lines.append("")
        lines.append("| objective | theory Spearman | theory regret | calibrated Spearman | calibrated regret |")
        lines.append("|---|---|---|---|---|")
        for o in ranking.GOALS:
            t, c = rk["summary"][o, "theory"], rk["summary"][o, "calibrated"]
            lines.append(f"| {o} | {t[0]:.3f} | {t[1]:.1%} | {c[0]:.3f} | {c[1]:.1%} |")
        lines.append("")
        lines.append(f"DEM {rk['dem_s']:.1f} s for the designs; the calibrated passes {rk['cal_s']:.1f} s with the "
                     f"library's new junctions ({rk['library']}).")
    c = result["costs"]
    lines.append("")
    lines.append(f"Cost: DEM references {c['dem']:.1f} s in all; theory passes {c['theory']:.2f} s; calibrated "
                 f"passes {c['calibrated']:.1f} s including the library build ("
                 + "; ".join(result["build"].values()) + ").")
    return "\n".join(lines)


if __name__ == "__main__":
    print(summary(run("--quick" in sys.argv)))
