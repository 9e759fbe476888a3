"""Where the analytic corner stops describing the DEM: a backed corner from 45 to 85 degrees.

Run:  python validation/coefficients_vs_angle/steep_corners.py

A steel chain of 20 beads turns by alpha into another of 20 (``corner(alpha, 20, 20)``, the
corner bead backed by a wall), 2d DEM with exits extended by 5 beads (the seed's measure),
against the leading pass.  The pass's ``ANALYTIC_BEND_LIMIT_DEG``
(:mod:`granular_graph.propagation`) is the steepest bend of the band where they agree.
Measured on 2026-12-15: 45: -3.5 %, 50: -3.0 %, 60: +1.0 %, 65: +7.5 %, 70: +61 %, 80: +281 %
(DEM over analytic): beyond about 60 degrees the backed corner bead redirects far more than T_C.
"""

from __future__ import annotations

from granular_graph.compare import cross_validate
from granular_graph.propagation import ANALYTIC_BEND_LIMIT_DEG
from granular_graph.topologies import corner


def main() -> None:
    print(f"analytic bend limit: {ANALYTIC_BEND_LIMIT_DEG} degrees")
    print("alpha  analytic (N)  DEM 2d (N)  DEM / analytic - 1")
    for a in (45.0, 50.0, 55.0, 60.0, 65.0, 70.0, 75.0, 80.0, 85.0):
        e = cross_validate(corner(a, 20, 20), mode="2d", exit="extend").to_dict()["exits"][0]
        print(f"{a:5.1f}  {e['amplitude_analytic']:12.4f}  {e['amplitude_dem']:10.4f}  {e['amplitude_rel_error']:+.1%}")


if __name__ == "__main__":
    main()
