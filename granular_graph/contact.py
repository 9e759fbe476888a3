r"""The contact law of two beads, and the exponents the analytic side derives from it.

Contract
--------
:data:`HERTZ` is the law every model of the package uses: a contact of overlap
:math:`\delta` pushes with :math:`F = K\delta^{n}`, :math:`n = 3/2`.  Every
exponent that follows from ``n`` is a property of the law object, so no other
module writes 1/6, 5/6, 6/5 or 3/2 as a literal.

Physics
-------
For a power law :math:`F = K\delta^n` the solitary wave of a chain has
strain :math:`\xi_m \propto F^{1/n}` and speed
:math:`V_s \propto \xi_m^{(n-1)/2} \propto F^{(n-1)/(2n)}` (Nesterenko), so
its bead velocities grow as :math:`v_m = V_s\xi_m \propto F^{(n+1)/(2n)}` and
the amplitude a velocity launches as :math:`F \propto v^{2n/(n+1)}`.  For
Hertz (:math:`n = 3/2`) these are the seed's :math:`V_s \propto F^{1/6}`,
:math:`V_{eff} \propto F^{5/6}` and :math:`F \propto v^{6/5}`.

Examples
--------
>>> HERTZ.exponent, HERTZ.speed_exponent, HERTZ.velocity_exponent, HERTZ.amplitude_exponent
(1.5, 0.16666666666666666, 0.8333333333333334, 1.2)
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ContactLaw", "HERTZ"]


@dataclass(frozen=True)
class ContactLaw:
    """A power-law contact ``F = K delta**exponent``.

    Attributes
    ----------
    exponent : float
        ``n`` in ``F = K delta^n`` (3/2 for Hertz).
    name : str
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


HERTZ = ContactLaw()
"""The elastic Hertz law of two spheres (or a sphere and a flat wall)."""
