"""``python -m granular_graph`` runs the ``granular-graph`` command."""

import sys

from .cli import main

sys.exit(main())
