"""Discrete element model of a scene: beads, Hertz contacts and channel walls.

``geometry`` compiles a graph into flat arrays, ``kernels`` integrates them
(numba), ``simulate`` runs a scene, ``analysis`` reads force histories.
"""

from .geometry import DemModel, build_model
from .simulate import DemResult, simulate

__all__ = ["DemModel", "build_model", "DemResult", "simulate"]
