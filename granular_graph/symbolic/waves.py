r"""Solitary-wave relations as sympy expressions: the quasi-particle and V_eff = A F^(5/6).

Contract
--------
This module is **the spec** of the quasi-particle.  :func:`wave_relations`
derives, from Nesterenko's long-wave solution of a chain whose contacts push
with :math:`F = K\delta^n` (``n`` read from
:data:`granular_graph.contact.HERTZ`, 3/2), everything the junction
coefficients need, and returns it as a frozen :class:`WaveRelations`:

* the quasi-particle ratios :math:`m_{eff}/m = 18\sqrt{10}\pi/133` and
  :math:`V_{eff}/v_m = 133/96`, by integrating momentum and energy over the hump;
* :math:`V_{eff} = A F^{5/6}` as a function of the particle force ``F``: the
  exponent (5/6) and the per-bead prefactor ``A``, in the chain constants and in
  the material parameters :math:`\rho, E, \nu, D`;
* the exponents that follow from ``n``: the speed's (1/6), the velocity's (5/6),
  the amplitude a velocity ratio maps to (6/5), the energy's (5/3).

The numeric side follows it and is pinned to it by ``tests/test_symbolic.py``
(``test_numeric_quasi_particle_follows_the_symbolic_spec`` and
``test_contact_law_exponents_are_the_derived_ones``):
``solitary.M_EFF_RATIO`` and ``solitary.V_EFF_RATIO`` are the floats of
:attr:`WaveRelations.m_eff_ratio` and :attr:`WaveRelations.v_eff_ratio`;
``solitary.effective_mass``, ``solitary.effective_velocity`` and
``solitary.amplitude_from_effective_velocity`` evaluate
:attr:`WaveRelations.mass` times that ratio and
:attr:`WaveRelations.prefactor_material` (``coefficients.log_prefactor`` is its
log); ``HERTZ.speed_exponent``, ``velocity_exponent``, ``amplitude_exponent``
and ``energy_exponent`` are the floats of the exponents derived here.  The one
input kept as a number is the measured ``solitary.PARTICLE_TO_CONTACT``, as the
symbol ``p``.

The long-wave solution is written for any ``n > 1`` (the profile
:math:`\cos^{2/(n-1)}`, the speed :math:`\sqrt{2/(n+1)}\,c\,\xi_m^{(n-1)/2}`,
which solve Nesterenko's equation with dispersion :math:`nD^2/(6(n+1))`), and
``n`` is substituted before the hump integrals, which sympy closes when
:math:`2/(n-1)` is an integer (n = 3/2, 2, 3, ...).

Examples
--------
>>> w = wave_relations()
>>> w.contact_exponent, w.speed_exponent, w.exponent, w.amplitude_exponent, w.energy_exponent
(3/2, 1/6, 5/6, 6/5, 5/3)
>>> w.v_eff_ratio, w.m_eff_ratio
(133/96, 18*sqrt(10)*pi/133)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from ..contact import HERTZ
from ..solitary import PARTICLE_TO_CONTACT

__all__ = ["WaveRelations", "wave_relations", "prefactor_value"]


@dataclass(frozen=True)
class WaveRelations:
    """The derived solitary-wave relations (all sympy objects).

    Attributes
    ----------
    symbols : dict
        Name -> Symbol: ``xi_m`` (peak strain), ``c`` (sound constant), ``K``
        (contact stiffness), ``D``, ``m`` (bead mass), ``F`` (particle force),
        ``p`` (particle / max contact force), ``rho``, ``E_r`` (reduced modulus
        E / (1 - nu^2)), ``s`` (hump coordinate), ``V_s``, ``n`` (contact exponent).
    contact_exponent : Rational
        ``n`` in :math:`F = K\\delta^n` (3/2), substituted for ``symbols["n"]``.
    profile, speed, peak_velocity : Expr
        :math:`\\xi = \\xi_m\\cos^4 s`, :math:`V_s`, :math:`v_m = V_s\\xi_m`.
    momentum, kinetic_energy, potential_energy, energy : Expr
        Integrals over one hump, in :math:`\\xi_m`.
    m_eff_ratio, v_eff_ratio : Expr
        :math:`m_{eff}/m = P^2/(2Em)`, :math:`V_{eff}/v_m = 2E/(P v_m)`.
    contact_force, strain : Expr
        :math:`F_m(\\xi_m)` and :math:`\\xi_m(F)` with :math:`F = p F_m`.
    effective_velocity : Expr
        :math:`V_{eff}(F)`.
    exponent : Rational
        :math:`d\\log V_{eff}/d\\log F` (5/6).
    speed_exponent : Rational
        :math:`d\\log V_s/d\\log F` (1/6).
    amplitude_exponent : Rational
        ``1 / exponent`` (6/5): :math:`F_t/F_i = (V_t/V_i)^{6/5}` at one bead kind.
    prefactor, prefactor_material : Expr
        :math:`A = V_{eff}/F^{5/6}` in (c, K, D, p) and in (rho, E_r, D, p).
    stiffness, sound_constant, mass : Expr
        :math:`K, c, m` of a bead kind in (rho, E_r, D).
    energy_exponent : Rational
        :math:`d\\log E/d\\log F` (5/3).
    seed_effective_velocity : Expr
        The seed's :math:`V_{eff} = 1.385(\\sqrt5/2)^4(\\pi\\rho(1-\\nu^2)/2E)^2V_s^5`
        with 1.385 replaced by the derived 133/96, in (V_s, rho, E_r).
    """

    symbols: dict
    contact_exponent: sp.Expr
    profile: sp.Expr
    speed: sp.Expr
    peak_velocity: sp.Expr
    momentum: sp.Expr
    kinetic_energy: sp.Expr
    potential_energy: sp.Expr
    energy: sp.Expr
    m_eff_ratio: sp.Expr
    v_eff_ratio: sp.Expr
    contact_force: sp.Expr
    strain: sp.Expr
    effective_velocity: sp.Expr
    exponent: sp.Expr
    speed_exponent: sp.Expr
    amplitude_exponent: sp.Expr
    prefactor: sp.Expr
    prefactor_material: sp.Expr
    stiffness: sp.Expr
    sound_constant: sp.Expr
    mass: sp.Expr
    energy_exponent: sp.Expr
    seed_effective_velocity: sp.Expr


def _log_slope(expr, F) -> sp.Expr:
    """d log(expr) / d log(F): the exponent of a power law in F."""
    return sp.simplify(F * sp.diff(sp.log(expr), F))


def wave_relations(contact_exponent=None) -> WaveRelations:
    """Derive the relations (cached per exponent: the first call takes about 0.3 s).

    Parameters
    ----------
    contact_exponent : number, optional
        ``n`` of the contact law :math:`F = K\\delta^n` (> 1); default
        ``HERTZ.exponent``.  Floats are read as the exact rational they stand for.

    Examples
    --------
    >>> w = wave_relations()
    >>> w.effective_velocity
    133*sqrt(5)*F**(5/6)*c/(240*D**(5/4)*K**(5/6)*p**(5/6))
    >>> wave_relations(2).speed_exponent   # a quadratic contact: V_s grows as F^(1/4)
    1/4
    """
    n = HERTZ.exponent if contact_exponent is None else contact_exponent
    return _derive(sp.nsimplify(n, rational=True))


@lru_cache(maxsize=None)
def _derive(n_value: sp.Rational) -> WaveRelations:
    xi, c, K, D, m, F, p = sp.symbols("xi_m c K D m F p", positive=True)
    rho, Er = sp.symbols("rho E_r", positive=True)
    n = sp.Symbol("n", positive=True)
    s, delta = sp.Symbol("s", real=True), sp.Symbol("delta", positive=True)

    def at_n(expr):
        # The solution is written for any n; the hump integrals close once n is a number.
        return expr.subs(n, n_value)

    # Nesterenko's solution: xi = xi_m cos^(2/(n-1))(k x), V_s = sqrt(2/(n+1)) c xi_m^((n-1)/2), s = k x
    # (for n = 3/2 solitary.py's cos^4(sqrt(10) x / (5 D)) and (2/sqrt5) c xi_m^(1/4)).
    wavenumber_d = at_n(sp.sqrt(6 * (n - 1) ** 2 / (n * (n + 1))))  # k D
    profile = xi * sp.cos(s) ** at_n(2 / (n - 1))
    speed = at_n(sp.sqrt(2 / (n + 1)) * c * xi ** ((n - 1) / 2))
    velocity = speed * profile  # bead velocity of a wave travelling at V_s: v = V_s xi
    per_s = 1 / wavenumber_d  # beads per unit of s (dx / D)
    hump = (s, -sp.pi / 2, sp.pi / 2)
    momentum = sp.integrate(per_s * m * velocity, hump)
    kinetic = sp.integrate(per_s * m * velocity**2 / 2, hump)
    contact_energy = sp.integrate(K * delta ** n_value, (delta, 0, D * profile))  # per contact
    potential = sp.integrate(per_s * contact_energy, hump).subs(K, c**2 * m / D ** (n_value + 1))
    energy = sp.simplify(kinetic + potential)
    peak = speed * xi
    m_eff_ratio = sp.simplify(momentum**2 / (2 * energy) / m)
    v_eff_ratio = sp.simplify(2 * energy / momentum / peak)
    contact = K * D**n_value * xi**n_value
    (strain,) = sp.solve(sp.Eq(F, p * contact), xi)
    v_eff = sp.powsimp(sp.powdenest(v_eff_ratio * peak.subs(xi, strain), force=True), force=True)
    exponent = _log_slope(v_eff, F)
    speed_exponent = _log_slope(speed.subs(xi, strain), F)
    prefactor = sp.simplify(v_eff / F**exponent)
    energy_exponent = _log_slope(m_eff_ratio * m * v_eff**2 / 2, F)
    # One bead kind: the seed's K_ij with R_i = R_j = D/2 and (1 - nu^2)/E = 1/E_r; c^2 = K D^(n+1) / m.
    R = D / 2
    stiffness = sp.Rational(4, 3) / (2 / Er) * sp.sqrt(R * R / (R + R))
    mass = rho * sp.pi * D**3 / 6
    sound = sp.sqrt(sp.simplify(stiffness * D ** (n_value + 1) / mass))
    prefactor_material = sp.simplify(prefactor.subs({c: sound, K: stiffness}))
    vs = sp.Symbol("V_s", positive=True)
    seed_v_eff = v_eff_ratio * (sp.sqrt(5) / 2) ** 4 * (sp.pi * rho / (2 * Er)) ** 2 * vs**5
    return WaveRelations(
        symbols={"xi_m": xi, "c": c, "K": K, "D": D, "m": m, "F": F, "p": p, "rho": rho, "E_r": Er,
                 "s": s, "V_s": vs, "n": n},
        contact_exponent=n_value,
        profile=profile, speed=speed, peak_velocity=peak, momentum=momentum, kinetic_energy=kinetic,
        potential_energy=potential, energy=energy, m_eff_ratio=m_eff_ratio, v_eff_ratio=v_eff_ratio,
        contact_force=contact, strain=strain, effective_velocity=v_eff, exponent=exponent,
        speed_exponent=speed_exponent, amplitude_exponent=1 / exponent,
        prefactor=prefactor, prefactor_material=prefactor_material, stiffness=stiffness,
        sound_constant=sound, mass=mass, energy_exponent=energy_exponent, seed_effective_velocity=seed_v_eff,
    )


def prefactor_value(bead) -> float:
    """A of ``bead`` (m/s per N^(5/6)) from the derived :attr:`WaveRelations.prefactor_material`.

    Examples
    --------
    >>> import math
    >>> from granular_graph.materials import DEFAULT_BEAD
    >>> from granular_graph.coefficients import log_prefactor
    >>> math.isclose(prefactor_value(DEFAULT_BEAD), math.exp(log_prefactor(DEFAULT_BEAD)), rel_tol=1e-12)
    True
    """
    w = wave_relations()
    sym = w.symbols
    mat = bead.material
    values = {sym["rho"]: mat.density, sym["E_r"]: mat.reduced_modulus, sym["D"]: bead.diameter,
              sym["p"]: PARTICLE_TO_CONTACT}
    return float(w.prefactor_material.subs(values))
