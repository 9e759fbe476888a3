"""Discrete element model of a scene: beads, Hertz contacts and channel walls.

``geometry`` compiles a graph into flat arrays, ``kernels`` integrates them
(numba), ``stepper`` drives the kernels (:class:`Stepper`, the public way to
step a model), ``wave`` holds the discrete solitary wave and the contact time,
``simulate`` runs a scene into a ``result`` (``batch``: many small scenes in one model,
:func:`simulate_many`), ``analysis`` reads force histories.
"""

from .geometry import DemModel, build_model
from .result import DemResult
from .simulate import simulate
from .batch import simulate_many
from .stepper import Stepper

__all__ = ["DemModel", "build_model", "DemResult", "simulate", "simulate_many", "Stepper"]
