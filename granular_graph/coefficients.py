r"""Transmission coefficients of the seed's quasi-particle theory (numeric).

Contract
--------
Functions of the bend angle ``alpha`` **in radians**, vectorised over numpy
arrays; they return amplitude ratios (particle force transmitted / incident).
``log_*`` variants return natural logs, finite for every alpha in [0, pi/2).

* split into two symmetric branches at +-alpha (seed Eq. Ts):
  :math:`T_S = \left(\frac{2\cos\alpha}{2\cos^2\alpha + 1}\right)^{6/5}`
* corner of bend alpha (seed Eq. Tc): :math:`T_C = (\cos\alpha)^{6/5}`
* recombination of two equal, simultaneous pulses arriving at +-alpha
  (seed Eq. Tr): :math:`T_M = \left(\frac{4\cos\alpha}{2\cos^2\alpha + 1}\right)^{6/5}`

Each is a quasi-particle velocity ratio raised to 6/5, since
:math:`V_{eff}\propto F^{5/6}` (see :mod:`granular_graph.solitary`).  A pulse
carries energy :math:`E\propto F^{5/3}`, so the energy fraction of a
coefficient is :math:`T^{5/3}`; a corner loses the fraction
:math:`\sin^2\alpha` of the incident energy.

Network laws of the seed's paper network, used by tests and reports:
:math:`N_0 = -1/\log(T_S\sqrt{T_C T_M})`, :math:`\xi_0 = 1/\log(T_M/T_C)`,
:math:`T^E_{middle} = (T_S\sqrt{T_C T_M})^{5/3}`, :math:`T^E_{side} = (T_S T_C)^{5/3}`.
At 35 degrees :math:`N_0 = 2.8815` and :math:`\xi_0 = 1.5568` (the seed prints
1.57, a rounding slip).

Examples
--------
>>> import numpy as np
>>> a = np.radians(35.0)
>>> print(f"{split(a):.4f} {corner(a):.4f} {recombine(a):.4f}")
0.6513 0.7871 1.4962
>>> print(f"{n0(a):.4f} {xi0(a):.4f}")
2.8815 1.5568
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "split",
    "corner",
    "recombine",
    "log_split",
    "log_corner",
    "log_recombine",
    "energy_fraction",
    "corner_energy_loss",
    "n0",
    "xi0",
    "te_middle",
    "te_side",
]

_EXP = 6.0 / 5.0


def _out(a):
    return float(a) if np.ndim(a) == 0 else a


def _cos(alpha):
    return np.cos(np.asarray(alpha, dtype=float))


def log_split(alpha):
    """log T_S of a symmetric two-way split at +-alpha."""
    c = _cos(alpha)
    return _out(_EXP * (np.log(2.0 * c) - np.log1p(2.0 * c * c)))


def log_corner(alpha):
    """log T_C of a corner of bend alpha."""
    return _out(_EXP * np.log(_cos(alpha)))


def log_recombine(alpha):
    """log T_M of two equal simultaneous pulses merging at +-alpha."""
    c = _cos(alpha)
    return _out(_EXP * (np.log(4.0 * c) - np.log1p(2.0 * c * c)))


def split(alpha):
    """T_S = (2 cos a / (2 cos^2 a + 1))^(6/5)."""
    return _out(np.exp(log_split(alpha)))


def corner(alpha):
    """T_C = cos(a)^(6/5)."""
    return _out(np.exp(log_corner(alpha)))


def recombine(alpha):
    """T_M = (4 cos a / (2 cos^2 a + 1))^(6/5)."""
    return _out(np.exp(log_recombine(alpha)))


def energy_fraction(amplitude_ratio):
    """Energy ratio of a pulse whose amplitude changes by ``amplitude_ratio`` (E ~ F^(5/3))."""
    return _out(np.asarray(amplitude_ratio, dtype=float) ** (5.0 / 3.0))


def corner_energy_loss(alpha):
    """Fraction of the incident energy a corner of bend alpha takes from the leading pulse: sin^2 a.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.radians([30.0, 45.0])
    >>> np.allclose(corner_energy_loss(a) + energy_fraction(corner(a)), 1.0)
    True
    """
    return _out(np.sin(np.asarray(alpha, dtype=float)) ** 2)


def n0(alpha):
    """Decay level N0 of the middle exit of the paper network: -1/log(T_S sqrt(T_C T_M))."""
    return _out(-1.0 / (np.asarray(log_split(alpha)) + 0.5 * (np.asarray(log_corner(alpha)) + log_recombine(alpha))))


def xi0(alpha):
    """Lateral decay length xi0 of the exits along y = N r: 1/log(T_M / T_C)."""
    return _out(1.0 / (np.asarray(log_recombine(alpha)) - log_corner(alpha)))


def te_middle(alpha):
    """Energy transmitted per level to the middle exit, (T_S sqrt(T_C T_M))^(5/3)."""
    return _out(np.exp(-5.0 / 3.0 / np.asarray(n0(alpha))))


def te_side(alpha):
    """Energy transmitted per level to a side exit, (T_S T_C)^(5/3)."""
    return _out(np.exp(5.0 / 3.0 * (np.asarray(log_split(alpha)) + log_corner(alpha))))
