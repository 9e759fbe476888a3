"""DEM transmission coefficients of single junctions against the quasi-particle theory.

Run:  python validation/junctions/run.py

For alpha = 30..45 degrees: a symmetric split, a corner and a symmetric merge,
each with 24-bead chains and an injected 40 N ideal solitary wave; the
coefficient is the seed's segment measure downstream over upstream.  The corner
is also run without its backing wall and with steel walls, in 3d and 2d, to
show what the corner support does to T_C.
"""

from __future__ import annotations

import math

from granular_graph import coefficients as coef
from granular_graph.dem import simulate
from granular_graph.dem.analysis import chain_amplitude
from granular_graph.materials import STEEL_420C
from granular_graph.topologies import corner, y_merge, y_split


def ratio(G, upstream, downstream, **kw):
    r = simulate(G, source="inject", amplitude=40.0, safety=300, **kw)
    return chain_amplitude(r, *downstream) / chain_amplitude(r, *upstream)


def main() -> None:
    print("alpha  T_S dem/theory   T_C dem/theory (3d)   T_M dem/theory")
    for a in (30.0, 35.0, 40.0, 45.0):
        rad = math.radians(a)
        ts = ratio(y_split(a, 24, 24), ("source", "split"), ("split", "exit.upper"))
        tc = ratio(corner(a, 24, 24), ("source", "corner"), ("corner", "exit"))
        tm = ratio(y_merge(a, 24, 24), ("source.upper", "merge"), ("merge", "exit"))
        print(f"{a:5.1f}  {ts:.4f}/{coef.split(rad):.4f} ({100 * (ts / coef.split(rad) - 1):+5.2f}%)  "
              f"{tc:.4f}/{coef.corner(rad):.4f} ({100 * (tc / coef.corner(rad) - 1):+5.2f}%)  "
              f"{tm:.4f}/{coef.recombine(rad):.4f} ({100 * (tm / coef.recombine(rad) - 1):+5.2f}%)")
    print("\nT_C at 35 degrees and the corner support (theory 0.7871):")
    G = corner(35.0, 24, 24)
    for label, kw in (("3d, VeroClear channel, backed", {}), ("2d, VeroClear, backed", {"mode": "2d"}),
                      ("3d, steel channel, backed", {"wall": STEEL_420C}),
                      ("3d, VeroClear, no backing wall", {"corner_backing": False}),
                      ("2d, VeroClear, no backing wall", {"mode": "2d", "corner_backing": False})):
        tc = ratio(G, ("source", "corner"), ("corner", "exit"), **kw)
        print(f"  {label:34s} {tc:.4f} ({100 * (tc / coef.corner(math.radians(35.0)) - 1):+6.2f}%)")


if __name__ == "__main__":
    main()
