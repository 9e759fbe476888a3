r"""Solitary-wave relations of a chain of identical Hertzian beads.

Contract
--------
Every function takes a :class:`~granular_graph.materials.Bead` and works on
scalars or numpy arrays of amplitudes.  An *amplitude* ``F`` is always the
seed's **particle force** (the mean of the two contact forces on a bead, peak
over time).  The long-wave theory is written in the **maximum contact force**
``F_m``; :func:`contact_from_particle` / :func:`particle_from_contact` are the
one place that converts between them.  The contact law and every exponent
(``F^(1/6)``, ``F^(5/6)``, ``v^(6/5)``, ...) are read from
:data:`granular_graph.contact.HERTZ`, never typed in here.

The quasi-particle relations here (``M_EFF_RATIO``, ``V_EFF_RATIO``,
:func:`effective_mass`, :func:`effective_velocity`,
:func:`amplitude_from_effective_velocity`) are float transcriptions of the
spec in :mod:`granular_graph.symbolic.waves` (m_eff/m = 18 sqrt(10) pi / 133,
V_eff/v_m = 133/96, V_eff = A F^(5/6) with the exponent derived from
``HERTZ.exponent``);
``tests/test_symbolic.py::test_numeric_quasi_particle_follows_the_symbolic_spec``
pins them to it to 1e-12.

Derivation (Nesterenko's long-wave solution)
--------------------------------------------
With contact force :math:`F = K\delta^{3/2}`, strain :math:`\xi = \delta/D`
and :math:`c^2 = K D^{5/2}/m = 2E/(\pi\rho(1-\nu^2))`, the chain obeys
:math:`u_{tt} = -c^2\partial_x\xi^{3/2}` plus dispersion, whose solitary wave is

.. math:: \xi(x) = \xi_m\cos^4\!\left(\frac{\sqrt{10}}{5D}x\right),\qquad
          V_s = \frac{2}{\sqrt5}\,c\,\xi_m^{1/4}

on one hump of width :math:`L = 5\pi D/\sqrt{10} \approx 4.97\,D`.  The peak
contact force is :math:`F_m = K D^{3/2}\xi_m^{3/2}`, so
:math:`V_s\propto F^{1/6}`.  Bead velocities are :math:`v = V_s\xi`, peak
:math:`v_m = V_s\xi_m`.  Integrating over the hump (Wallis integrals of
:math:`\cos^{2n}`):

* momentum :math:`P = \tfrac38 (L/D)\, m v_m`,
* kinetic energy :math:`\tfrac12\cdot\tfrac{35}{128}(L/D)\, m v_m^2`,
  potential energy :math:`\tfrac12\cdot\tfrac{63}{256}(L/D)\, m v_m^2`.

The quasi-particle carrying the same momentum and energy has
:math:`m_{eff} = P^2/2E = 1.3445\,m` and :math:`V_{eff} = 2E/P = 1.3854\,v_m`,
the seed's 1.345 and 1.385 (its :math:`V_{eff}` formula is exactly
:math:`1.385\,\xi_m V_s`).  Hence :math:`V_{eff}\propto\xi_m^{5/4}\propto
F^{5/6}` and the energy :math:`E\propto F^{5/3}`: velocity ratios map to
amplitude ratios as :math:`F_t/F_i = (V_t/V_i)^{6/5}`.  (The seed's text
writes :math:`V_t/V_i = (F_t/F_i)^{6/5}`, which is inverted; its final
coefficients use the correct direction.)

Constants of the exact discrete wave
------------------------------------
Two dimensionless numbers are properties of the exact solitary wave of the
*discrete* Hertz chain and cannot be read off the continuum solution; they
were computed once by integrating a 70-bead chain to 1e-12 relative tolerance
(``validation/solitary_wave/measure.py``; re-checked by
``tests/test_solitary.py``).  By the scaling symmetry of the Hertz chain they
are the same for every material, size and amplitude:

* ``PARTICLE_TO_CONTACT = F / F_m = 0.7073239`` (the continuum profile would give
  :math:`\cos^6(\sqrt{10}/10) = 0.737`);
* ``DISCRETE_SPEED_RATIO = 1.0123974``: the discrete wave at a given ``F_m``
  travels 1.24 % faster than the long-wave :math:`V_s`.  Arrival times use the
  discrete speed (:func:`wave_speed`); :func:`long_wave_speed` is the formula.

Striker
-------
:func:`striker_amplitude` models the impact as the elastic hard-sphere
collision of the striker (mass ``m_s``) with the quasi-particle at rest, the
same model the junction coefficients use: :math:`V_{eff} = 2m_s v_0/(m_s +
m_{eff})`, hence :math:`F\propto v_0^{6/5}`.  For the seed's steel bead and
striker (:data:`~granular_graph.excitation.DEFAULT_STRIKER_VELOCITY`) it gives
49.32 N; the exact discrete chain gives 49.37 N and the seed quotes 48.7 N.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import ExcitationError
from .contact import HERTZ, bead_bead_stiffness
from .materials import Bead

__all__ = [
    "WIDTH_DIAMETERS",
    "M_EFF_RATIO",
    "V_EFF_RATIO",
    "PARTICLE_TO_CONTACT",
    "DISCRETE_SPEED_RATIO",
    "SEED_M_EFF_RATIO",
    "SEED_V_EFF_RATIO",
    "sound_constant",
    "contact_from_particle",
    "particle_from_contact",
    "max_strain",
    "long_wave_speed",
    "wave_speed",
    "log_wave_speed",
    "pulse_width",
    "pulse_duration",
    "peak_particle_velocity",
    "effective_mass",
    "effective_velocity",
    "seed_effective_velocity",
    "amplitude_from_effective_velocity",
    "momentum",
    "energy",
    "amplitude_from_energy",
    "striker_amplitude",
]


def _wallis(n: int) -> float:
    """Integral of cos^(2n)(s) over one hump s in [-pi/2, pi/2]."""
    return math.pi * math.prod(range(1, 2 * n, 2)) / math.prod(range(2, 2 * n + 1, 2))


WIDTH_DIAMETERS = 5.0 * math.pi / math.sqrt(10.0)
"""Hump width of the long-wave solitary wave, in bead diameters (4.967)."""

# Over the hump, dx = (L/pi) ds with s the cosine argument.
_HUMP = WIDTH_DIAMETERS / math.pi
_MOMENTUM = _HUMP * _wallis(2)  # P / (m v_m)
_ENERGY = 0.5 * _HUMP * (_wallis(4) + _wallis(5))  # (kinetic + potential) / (m v_m^2)

M_EFF_RATIO = _MOMENTUM**2 / (2.0 * _ENERGY)
"""m_eff / m of the quasi-particle, derived: 1.3445 (the seed: 1.345)."""

V_EFF_RATIO = 2.0 * _ENERGY / _MOMENTUM
"""V_eff / v_m of the quasi-particle, derived: 1.3854 (the seed: 1.385)."""

SEED_M_EFF_RATIO = 1.345
SEED_V_EFF_RATIO = 1.385

PARTICLE_TO_CONTACT = 0.7073239
"""Particle force over maximum contact force of the exact discrete solitary wave (measured)."""

DISCRETE_SPEED_RATIO = 1.0123974
"""Speed of the exact discrete solitary wave over the long-wave V_s at equal F_m (measured)."""


def _amplitude(value, name: str = "amplitude"):
    a = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(a)) or np.any(a <= 0.0):
        raise ExcitationError(f"{name} must be positive and finite (N), got {value!r}")
    return a


def _out(a):
    return float(a) if np.ndim(a) == 0 else a


def sound_constant(bead: Bead) -> float:
    """c = sqrt(2E / (pi rho (1 - nu^2))) in m/s, the long-wave speed scale.

    Examples
    --------
    >>> from granular_graph.materials import DEFAULT_BEAD
    >>> round(sound_constant(DEFAULT_BEAD), 1)
    4208.6
    """
    mat = bead.material
    return math.sqrt(2.0 * mat.reduced_modulus / (math.pi * mat.density))


def contact_from_particle(amplitude):
    """Maximum contact force F_m of the solitary wave whose particle force is ``amplitude``.

    Examples
    --------
    >>> round(contact_from_particle(48.7), 2)
    68.85
    """
    return _out(_amplitude(amplitude) / PARTICLE_TO_CONTACT)


def particle_from_contact(contact_force):
    """Particle force F of the solitary wave whose maximum contact force is ``contact_force``.

    Examples
    --------
    >>> round(particle_from_contact(contact_from_particle(12.5)), 12)
    12.5
    """
    return _out(_amplitude(contact_force, "contact force") * PARTICLE_TO_CONTACT)


def max_strain(bead: Bead, amplitude):
    """Peak strain xi_m = delta_m / D = (F_m / (K D^(3/2)))^(2/3) of the wave."""
    fm = _amplitude(amplitude) / PARTICLE_TO_CONTACT
    k = bead_bead_stiffness(bead, bead)
    return _out((fm / (k * bead.diameter**HERTZ.exponent)) ** HERTZ.strain_exponent)


def long_wave_speed(bead: Bead, amplitude):
    """Nesterenko's long-wave speed V_s = (2/sqrt 5) c xi_m^(1/4), in m/s.

    Equal to 0.6802 (2E/(D(1-nu^2)))^(1/3) F_m^(1/6) rho^(-1/2).
    """
    xi_m = np.asarray(max_strain(bead, amplitude))
    return _out(2.0 / math.sqrt(5.0) * sound_constant(bead) * xi_m**HERTZ.wave_strain_speed_exponent)


def _log_speed_offset(bead: Bead) -> float:
    # log V = offset + log(F) / 6, gathered once so propagation can stay in log space.
    k = bead_bead_stiffness(bead, bead)
    return (
        math.log(DISCRETE_SPEED_RATIO * 2.0 / math.sqrt(5.0) * sound_constant(bead))
        - (math.log(PARTICLE_TO_CONTACT) + math.log(k) + HERTZ.exponent * math.log(bead.diameter))
        * HERTZ.speed_exponent
    )


def log_wave_speed(bead: Bead, log_amplitude):
    """Natural log of :func:`wave_speed`, from the log of the amplitude (no underflow).

    Examples
    --------
    >>> import math
    >>> from granular_graph.materials import DEFAULT_BEAD
    >>> math.isclose(log_wave_speed(DEFAULT_BEAD, math.log(48.7)),
    ...              math.log(wave_speed(DEFAULT_BEAD, 48.7)))
    True
    >>> log_wave_speed(DEFAULT_BEAD, math.log(1e-300)) > -1e3
    True
    """
    return _out(_log_speed_offset(bead) + np.asarray(log_amplitude, dtype=float) * HERTZ.speed_exponent)


def wave_speed(bead: Bead, amplitude):
    """Speed of the discrete solitary wave of particle force ``amplitude``, in m/s.

    It grows as F^(1/6); it is the long-wave speed times ``DISCRETE_SPEED_RATIO``.

    Examples
    --------
    >>> from granular_graph.materials import DEFAULT_BEAD
    >>> round(wave_speed(DEFAULT_BEAD, 49.37), 1)
    565.6
    """
    return _out(DISCRETE_SPEED_RATIO * np.asarray(long_wave_speed(bead, amplitude)))


def pulse_width(bead: Bead) -> float:
    """Spatial width of the pulse, 5 pi D / sqrt(10) (about 5 diameters), in m."""
    return WIDTH_DIAMETERS * bead.diameter


def pulse_duration(bead: Bead, amplitude):
    """Time the pulse takes to pass a bead: width / speed, in s."""
    return _out(pulse_width(bead) / np.asarray(wave_speed(bead, amplitude)))


def peak_particle_velocity(bead: Bead, amplitude):
    """Peak bead velocity v_m = V_s xi_m of the long-wave solution, in m/s."""
    return _out(np.asarray(long_wave_speed(bead, amplitude)) * np.asarray(max_strain(bead, amplitude)))


def effective_mass(bead: Bead) -> float:
    """Quasi-particle mass m_eff = 1.3445 m, in kg."""
    return M_EFF_RATIO * bead.mass


def effective_velocity(bead: Bead, amplitude):
    """Quasi-particle velocity V_eff = 1.3854 v_m (grows as F^(5/6)), in m/s."""
    return _out(V_EFF_RATIO * np.asarray(peak_particle_velocity(bead, amplitude)))


def seed_effective_velocity(bead: Bead, amplitude):
    """The seed's V_eff = 1.385 (sqrt5/2)^4 (pi rho (1-nu^2)/(2E))^2 V_s^5, for comparison."""
    mat = bead.material
    vs = np.asarray(long_wave_speed(bead, amplitude))
    return _out(
        SEED_V_EFF_RATIO
        * (math.sqrt(5.0) / 2.0) ** 4
        * (math.pi * mat.density * (1.0 - mat.poisson_ratio**2) / (2.0 * mat.youngs_modulus)) ** 2
        * vs**5
    )


def amplitude_from_effective_velocity(bead: Bead, velocity):
    """Inverse of :func:`effective_velocity`: the particle force whose V_eff is ``velocity``.

    Examples
    --------
    >>> from granular_graph.materials import DEFAULT_BEAD
    >>> v = effective_velocity(DEFAULT_BEAD, 30.0)
    >>> round(amplitude_from_effective_velocity(DEFAULT_BEAD, v), 9)
    30.0
    """
    v = _amplitude(velocity, "effective velocity")
    # V_eff = V_EFF_RATIO (2/sqrt5) c xi_m^(5/4), inverted for xi_m, then F = ratio K D^(3/2) xi_m^(3/2).
    n = HERTZ.exponent
    xi = (v / (V_EFF_RATIO * 2.0 / math.sqrt(5.0) * sound_constant(bead))) ** (1.0 / (1.0 + HERTZ.wave_strain_speed_exponent))
    k = bead_bead_stiffness(bead, bead)
    return _out(PARTICLE_TO_CONTACT * k * bead.diameter**n * xi**n)


def momentum(bead: Bead, amplitude):
    """Momentum of the pulse, m_eff V_eff, in kg m/s (grows as F^(5/6))."""
    return _out(effective_mass(bead) * np.asarray(effective_velocity(bead, amplitude)))


def energy(bead: Bead, amplitude):
    """Energy of the pulse, m_eff V_eff^2 / 2, in J (grows as F^(5/3))."""
    return _out(0.5 * effective_mass(bead) * np.asarray(effective_velocity(bead, amplitude)) ** 2)


def amplitude_from_energy(bead: Bead, pulse_energy):
    """Inverse of :func:`energy`: the particle force (N) of the pulse carrying ``pulse_energy`` (J).

    The energy grows as ``F**HERTZ.energy_exponent`` (5/3) exactly, so one
    evaluation at 1 N inverts it.

    Examples
    --------
    >>> from granular_graph.materials import DEFAULT_BEAD
    >>> round(amplitude_from_energy(DEFAULT_BEAD, energy(DEFAULT_BEAD, 48.7)), 9)
    48.7
    """
    e = _amplitude(pulse_energy, "pulse energy")
    return _out((e / energy(bead, 1.0)) ** (1.0 / HERTZ.energy_exponent))


def striker_amplitude(bead: Bead, velocity, *, striker_mass: float | None = None):
    """Incident particle force of the wave launched by a striker hitting the chain.

    Elastic collision of the striker with the quasi-particle at rest:
    V_eff = 2 m_s v / (m_s + m_eff); the amplitude grows as v^(6/5).

    Parameters
    ----------
    bead : Bead
        The chain's bead.
    velocity : float or ndarray
        Striker velocity in m/s (> 0).
    striker_mass : float, optional
        Striker mass in kg; default the bead's mass (a striker bead like the others).

    Examples
    --------
    >>> from granular_graph.materials import DEFAULT_BEAD
    >>> round(striker_amplitude(DEFAULT_BEAD, 0.44), 1)
    49.3
    """
    v = _amplitude(velocity, "striker velocity")
    ms = bead.mass if striker_mass is None else float(_amplitude(striker_mass, "striker mass"))
    return amplitude_from_effective_velocity(bead, 2.0 * ms * v / (ms + effective_mass(bead)))
