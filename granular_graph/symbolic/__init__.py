"""Symbolic derivations (sympy): coefficients from collisions, network laws, per-exit closed forms.

Contract
--------
Importing this package imports sympy (about 0.3 s); ``granular_graph`` itself
does not.  Every result is a sympy expression in the symbols of
:mod:`~granular_graph.symbolic.symbols` (``alpha`` in radians), built by code,
and derived -- not typed in -- from Nesterenko's solitary wave of the contact
law :data:`granular_graph.contact.HERTZ` and the quasi-particle collision
equations.  Derivations are cached per process.

This package is the spec of the physics the numeric modules evaluate in
floats: :mod:`granular_graph.solitary`'s quasi-particle (``M_EFF_RATIO``,
``V_EFF_RATIO``, ``effective_velocity``), the contact law's exponents and
:mod:`granular_graph.coefficients`' junction closed forms and network laws are
pinned to it by ``tests/test_symbolic.py``.

* :mod:`.waves`: the quasi-particle and V_eff = A F^(5/6) from the solitary wave;
* :mod:`.collisions`: T_S, T_C, T_M from the seed's collisions, and the general
  k-way, asymmetric, mixed-bead junctions;
* :mod:`.laws`: the paper network's per-level word (stated), and from it N0, xi0,
  T^E_middle, T^E_side; the static even split;
* :mod:`.exits`: a closed form per exit of any scene, with its interval of validity;
* :mod:`.numeric`: :func:`to_numeric`, the one bridge to numpy;
* :mod:`.theory`: ``docs/theory.md``, rendered from all of the above.

Examples
--------
>>> from granular_graph.symbolic import coefficients, network_laws
>>> coefficients()["T_M"]
4*2**(2/5)*(cos(alpha)/(2*cos(alpha)**2 + 1))**(6/5)
>>> round(float(network_laws().n0.subs("alpha", 0.6108652382)), 4)
2.8815
"""

from .collisions import (
    coefficients,
    corner_coefficient,
    general_merge,
    general_split,
    merge_amplitude,
    merge_coefficient,
    seed_derivations,
    seed_forms,
    split_coefficients,
)
from .exits import ExitForm, ExitForms, exit_forms
from .laws import PER_LEVEL_WORD, NetworkLaws, exit_word, network_laws, static_forces
from .numeric import NumericFunction, SymbolicError, canonical_args, to_numeric
from .symbols import ALPHA, F_I, T_C, T_M, T_S
from .waves import WaveRelations, wave_relations

__all__ = [
    "ALPHA", "F_I", "T_S", "T_C", "T_M",
    "WaveRelations", "wave_relations",
    "seed_derivations", "seed_forms", "coefficients", "general_split", "general_merge",
    "split_coefficients", "corner_coefficient", "merge_coefficient", "merge_amplitude",
    "NetworkLaws", "network_laws", "static_forces", "PER_LEVEL_WORD", "exit_word",
    "ExitForm", "ExitForms", "exit_forms",
    "SymbolicError", "NumericFunction", "to_numeric", "canonical_args",
]
