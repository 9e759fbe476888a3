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

import os
import sys
from pathlib import Path


def _user_cache_dir() -> Path:
    """The per-user cache directory of granular-graph, by the platform's convention."""
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local"
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "granular-graph"


# numba's cache=True writes compiled kernels beside their source by default, i.e. into
# site-packages/granular_graph/dem/__pycache__ after a `pip install .`; pip does not remove
# those files on uninstall, and the directory they keep then shadows a later editable install
# (`import granular_graph` finds an empty namespace package).  A per-user directory cannot:
# numba keys its entries by the source file's path and content, so installs do not mix.  Set
# before any numba import (numba reads it when it loads); a user's own NUMBA_CACHE_DIR wins.
os.environ.setdefault("NUMBA_CACHE_DIR", str(_user_cache_dir() / "numba"))
if "numba" in sys.modules:  # loaded before us, its configuration already read: re-read it
    getattr(sys.modules["numba"].config, "reload_config", lambda: None)()

from .errors import GranularGraphError  # noqa: E402  (after the cache directory is set)
from .materials import DEFAULT_BEAD, Bead, Material  # noqa: E402
from .network import validate  # noqa: E402
from .propagation import compile_scene, propagate  # noqa: E402
from .topologies import chain, corner, from_spec, load_scene, paper_network, y_merge, y_split  # noqa: E402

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
