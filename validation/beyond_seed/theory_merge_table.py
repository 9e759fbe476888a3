"""The measured error of the seed's merge rule, per angle: granular_graph/data/theory_merge_error.json.

Run:  python validation/beyond_seed/theory_merge_table.py [--cache DIR]

For symmetric two-input merges of the paper network (bends 30, 35, 40, 45 and 55 degrees; 6-, 10- and
16-bead branches; into a link and into an exit chain), the junction library's DEM response surface
R(s, Delta) against what the seed's rule sends on: the first pulse alone through T_C of its bend
(``T_C (1 - s)`` in the surface's normalisation).  Per angle, the worst |theory / DEM - 1| over the
bead counts and ends, on the surfaces' grid; :mod:`granular_graph.envelope` interpolates it to flag
an unequal merge at the theory level with its expected error.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

if not __package__:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import numpy as np  # noqa: E402

from granular_graph import coefficients as coef  # noqa: E402
from granular_graph.calibration import DELTA_GRID, S_GRID, JunctionLibrary, calibrate_scene  # noqa: E402
from granular_graph.topologies import paper_network  # noqa: E402

OUT = Path(__file__).resolve().parents[2] / "granular_graph" / "data" / "theory_merge_error.json"
ANGLES = (30.0, 35.0, 40.0, 45.0, 55.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache")
    lib = JunctionLibrary(ap.parse_args().cache)
    s = np.array(S_GRID)[:, None]
    tables = {}
    for a in ANGLES:
        worst = np.zeros((len(S_GRID), len(DELTA_GRID)))
        for nb in (6, 10, 16):
            cal = calibrate_scene(paper_network(3, a, nb), lib)
            for resp in cal.merge.values():
                r = np.array(resp.surfaces[0].r)
                worst = np.maximum(worst, np.abs(coef.corner(math.radians(a)) * (1 - s) / r - 1))
        tables[f"{a:g}"] = np.round(worst, 3).tolist()
        print(f"{a:g} deg: worst {worst.max():.2f}, at s = 0: {worst[0, 0]:.3f}")
    OUT.parent.mkdir(exist_ok=True)
    OUT.write_text(json.dumps({"source": "validation/beyond_seed/theory_merge_table.py (3d DEM, VeroClear "
                                         "channel, backed corners, free exits; 2026-12-15)",
                               "s_grid": list(S_GRID), "delta_grid": list(DELTA_GRID), "angles_deg": list(ANGLES),
                               "error": tables}, indent=1))
    print(f"written {OUT}; {lib.stats.describe()}")


if __name__ == "__main__":
    main()
