"""granular-graph: networks of granular chains that split, bend and recombine solitary waves.

The main entry points, re-exported here:

* :func:`~granular_graph.topologies.paper_network` and the other builders, and
  :func:`~granular_graph.topologies.load_scene` for TOML scene files;
* :func:`~granular_graph.network.validate`, the scene schema's checks;
* :func:`~granular_graph.propagation.propagate`, the analytic quasi-particle pass.

Examples
--------
>>> import granular_graph as gg
>>> res = gg.propagate(gg.paper_network(2), amplitude=10.0)
>>> [row.path["M"] for row in res.exits]
[0, 1, 0]
"""

from .errors import GranularGraphError
from .materials import DEFAULT_BEAD, Bead, Material
from .network import validate
from .propagation import compile_scene, propagate
from .topologies import chain, corner, from_spec, load_scene, paper_network, y_merge, y_split

__version__ = "0.1.0"

__all__ = [
    "GranularGraphError",
    "DEFAULT_BEAD",
    "Bead",
    "Material",
    "validate",
    "compile_scene",
    "propagate",
    "chain",
    "corner",
    "y_split",
    "y_merge",
    "paper_network",
    "from_spec",
    "load_scene",
]
