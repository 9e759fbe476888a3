r"""The contact law of two beads: force, stiffness mixing, and the exponents the analytic side derives.

Contract
--------
:data:`HERTZ` is the law every model of the package uses: a contact of overlap
:math:`\delta > 0` pushes with :math:`F = K\delta^{n}`, :math:`n = 3/2`, and
nothing in tension.  This module owns

* the exponent ``n`` and every exponent that follows from it (properties of
  :class:`ContactLaw`), so no other module writes 1/6, 5/6, 6/5, 2/3 or 3/2 as
  a literal;
* the stiffness ``K`` of two bodies (:func:`hertz_stiffness`,
  :func:`bead_bead_stiffness`, :func:`bead_wall_stiffness`; ``materials``
  re-exports them for older imports);
* the contact force, stored energy and dissipated power as plain functions of
  ``(K, delta, rate)`` (:meth:`ContactLaw.force`, :meth:`ContactLaw.energy`,
  :meth:`ContactLaw.dissipation`).  The numba kernels evaluate the *same* law
  through one ``@njit(inline="always")`` triple in
  :mod:`granular_graph.dem.kernels` (``contact_force``, ``contact_energy``,
  ``contact_dissipation``); ``tests/test_contact.py`` pins the two to each
  other.  (The kernel triple lives beside the kernels, not here, because
  numba's on-disk cache of a kernel is invalidated only by edits to its own
  file: a law edited in another module would leave stale compiled kernels.)

Physics
-------
Stiffness (the seed's :math:`K_{ij}`):

.. math:: K_{ij} = \frac{4}{3}\left(\frac{1-\nu_i^2}{E_i}
          + \frac{1-\nu_j^2}{E_j}\right)^{-1}
          \left(\frac{R_i R_j}{R_i + R_j}\right)^{1/2};

a flat wall is a body of infinite radius, for which the radius factor tends to
:math:`R_i`; two identical spheres give :math:`K = E\sqrt{2R}/(3(1-\nu^2))`.

Exponents.  For a power law :math:`F = K\delta^n` the solitary wave of a chain
has strain :math:`\xi_m \propto F^{1/n}` and speed
:math:`V_s \propto \xi_m^{(n-1)/2} \propto F^{(n-1)/(2n)}` (Nesterenko), so its
bead velocities grow as :math:`v_m = V_s\xi_m \propto F^{(n+1)/(2n)}`, its
energy as :math:`F^{(n+1)/n}`, and the amplitude a velocity launches as
:math:`F \propto v^{2n/(n+1)}`.  For Hertz (:math:`n = 3/2`) these are the
seed's :math:`V_s \propto F^{1/6}`, :math:`V_{eff} \propto F^{5/6}`,
:math:`E \propto F^{5/3}` and :math:`F \propto v^{6/5}`.

Adding a contact law (e.g. dissipative)
---------------------------------------
A law whose force depends on the overlap rate, such as Hertz with the damping
:math:`F = K\delta^{3/2} + \gamma K\delta^{1/2}\dot\delta`, touches at most
four modules:

1. **this module**: a :class:`ContactLaw` (or subclass) whose ``force``,
   ``energy`` (the recoverable part, whose overlap derivative is the elastic
   force) and ``dissipation`` (the power :math:`F_d\dot\delta` of the
   non-conservative part) state it, with its parameter (``gamma``) as a field;
   its ``exponent`` keeps the analytic exponents right;
2. **dem/kernels.py**: the same three functions as the ``@njit(inline="always")``
   triple, and ``DISSIPATIVE = True``.  The kernels already pass the overlap
   rate to ``contact_force`` and, when ``DISSIPATIVE`` is set, integrate
   ``contact_dissipation`` into the run's dissipated work, which the recorded
   total energy includes, so the energy check of every run keeps its meaning;
3. **dem/geometry.py**, only if the law has a per-contact parameter: an array
   beside ``contact_k`` (and ``wall_k`` / ``channel_k``);
4. **materials.py**, only if that parameter is a material property (a
   restitution coefficient).

The analytic passes, ``solitary.py`` and ``dem/simulate.py`` read the law
through :data:`HERTZ` and the kernels and need no change.

Examples
--------
>>> HERTZ.exponent, HERTZ.speed_exponent, HERTZ.velocity_exponent, HERTZ.amplitude_exponent
(1.5, 0.16666666666666666, 0.8333333333333334, 1.2)
>>> round(HERTZ.force(7.05e9, 1e-6), 6)   # N: K delta^(3/2) at a micrometre
7.05
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # materials imports this module (re-exports); no runtime import back
    from .materials import Bead, Material

__all__ = ["ContactLaw", "HERTZ", "hertz_stiffness", "bead_bead_stiffness", "bead_wall_stiffness"]


@dataclass(frozen=True)
class ContactLaw:
    """A power-law contact ``F = K delta**exponent`` (compression only, elastic).

    Attributes
    ----------
    exponent : float
        ``n`` in ``F = K delta^n`` (3/2 for Hertz).
    name : str

    Examples
    --------
    >>> law = ContactLaw(exponent=1.0, name="linear")   # a linear spring chain
    >>> law.speed_exponent, law.strain_exponent
    (0.0, 1.0)
    """

    exponent: float = 1.5
    name: str = "hertz"

    @property
    def speed_exponent(self) -> float:
        """``(n - 1) / (2 n)``: the solitary-wave speed grows as ``F**speed_exponent`` (1/6 for Hertz)."""
        n = self.exponent
        return (n - 1.0) / (2.0 * n)

    @property
    def velocity_exponent(self) -> float:
        """``(n + 1) / (2 n)``: bead and quasi-particle velocities grow as ``F**velocity_exponent`` (5/6)."""
        n = self.exponent
        return (n + 1.0) / (2.0 * n)

    @property
    def amplitude_exponent(self) -> float:
        """``2 n / (n + 1)``: the amplitude grows as ``velocity**amplitude_exponent`` (6/5)."""
        n = self.exponent
        return 2.0 * n / (n + 1.0)

    @property
    def strain_exponent(self) -> float:
        """``1 / n``: overlaps and strains grow as ``F**strain_exponent`` (2/3)."""
        return 1.0 / self.exponent

    @property
    def energy_exponent(self) -> float:
        """``(n + 1) / n``: a pulse's energy grows as ``F**energy_exponent`` (5/3)."""
        return 2.0 * self.velocity_exponent

    @property
    def wave_strain_speed_exponent(self) -> float:
        """``(n - 1) / 2``: the long-wave speed grows as ``xi_m**wave_strain_speed_exponent`` (1/4)."""
        return 0.5 * (self.exponent - 1.0)

    def force(self, k, delta, rate=0.0):
        """Contact force (N) at overlap ``delta`` (m), zero in tension.

        Parameters
        ----------
        k : float or ndarray
            Stiffness in N/m^n.
        delta : float or ndarray
            Overlap (m); <= 0 means apart.
        rate : float or ndarray
            Overlap rate d(delta)/dt (m/s); an elastic law ignores it.

        Examples
        --------
        >>> HERTZ.force(2.0, np.array([-1.0, 0.0, 4.0]))
        array([ 0.,  0., 16.])
        """
        d = np.maximum(np.asarray(delta, dtype=float), 0.0)
        return _out(k * d**self.exponent)

    def energy(self, k, delta):
        """Stored (recoverable) energy (J): ``K delta^(n+1) / (n+1)``, whose derivative is the force.

        Examples
        --------
        >>> HERTZ.energy(2.0, 4.0)   # (2/5) 2 4^(5/2)
        25.6
        """
        d = np.maximum(np.asarray(delta, dtype=float), 0.0)
        n = self.exponent
        return _out(k * d ** (n + 1.0) / (n + 1.0))

    def dissipation(self, k, delta, rate):
        """Power (W) the non-conservative part of the force absorbs: 0 for an elastic law.

        Examples
        --------
        >>> HERTZ.dissipation(2.0, 4.0, 1.0)
        0.0
        """
        return _out(np.zeros(np.broadcast(np.asarray(k), np.asarray(delta), np.asarray(rate)).shape))

    def stiffness(self, compliance_i, radius_i, compliance_j, radius_j):
        """Stiffness of two bodies: :func:`hertz_stiffness` (the Hertz law's K)."""
        return hertz_stiffness(compliance_i, radius_i, compliance_j, radius_j)


def _out(a):
    return float(a) if np.ndim(a) == 0 else a


HERTZ = ContactLaw()
"""The elastic Hertz law of two spheres (or a sphere and a flat wall)."""


def hertz_stiffness(compliance_i, radius_i, compliance_j, radius_j):
    """Hertz stiffness K_ij of two bodies from their compliances and radii.

    Parameters
    ----------
    compliance_i, compliance_j : float or ndarray
        (1 - nu^2) / E of each body, in 1/Pa.
    radius_i, radius_j : float or ndarray
        Radii in metres; ``numpy.inf`` for a flat wall.

    Returns
    -------
    float or ndarray
        K in N/m^(3/2), such that F = K delta^(3/2).

    Examples
    --------
    Two identical spheres give K = E sqrt(2R) / (3 (1 - nu^2)):

    >>> import math
    >>> c = (1 - 0.28**2) / 200e9
    >>> K = hertz_stiffness(c, 0.00475, c, 0.00475)
    >>> math.isclose(K, 200e9 * math.sqrt(0.0095) / (3 * (1 - 0.28**2)))
    True
    """
    ci, ri, cj, rj = (x if isinstance(x, float) else np.asarray(x, dtype=float)
                      for x in (compliance_i, radius_i, compliance_j, radius_j))
    # 1/(1/Ri + 1/Rj) is the reduced radius; it tends to Ri for a wall (Rj = inf).
    k = (4.0 / 3.0) / (ci + cj) * np.sqrt(1.0 / (1.0 / ri + 1.0 / rj))
    return float(k) if np.ndim(k) == 0 else k


def bead_bead_stiffness(a: Bead, b: Bead) -> float:
    """Hertz stiffness of the contact of two beads (the seed's K_ij).

    Examples
    --------
    >>> from granular_graph.materials import DEFAULT_BEAD
    >>> round(bead_bead_stiffness(DEFAULT_BEAD, DEFAULT_BEAD) / 1e9, 4)
    7.0506
    """
    return hertz_stiffness(a.material.compliance, a.radius, b.material.compliance, b.radius)


def bead_wall_stiffness(bead: Bead, wall: Material) -> float:
    """Hertz stiffness of a bead against a flat wall (a body of infinite radius).

    Examples
    --------
    >>> from granular_graph.materials import DEFAULT_BEAD, VEROCLEAR
    >>> round(bead_wall_stiffness(DEFAULT_BEAD, VEROCLEAR) / 1e6, 2)
    258.41
    """
    return hertz_stiffness(bead.material.compliance, bead.radius, wall.compliance, math.inf)
