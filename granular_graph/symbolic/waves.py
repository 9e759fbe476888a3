r"""Solitary-wave relations as sympy expressions: the quasi-particle and V_eff = A F^(5/6).

Contract
--------
:func:`wave_relations` derives, from Nesterenko's long-wave solution that
:mod:`granular_graph.solitary` states, everything the junction coefficients
need, and returns it as a frozen :class:`WaveRelations`:

* the quasi-particle ratios :math:`m_{eff}/m = 18\sqrt{10}\pi/133` and
  :math:`V_{eff}/v_m = 133/96`, by integrating momentum and energy over the hump
  (``solitary.M_EFF_RATIO`` and ``V_EFF_RATIO`` are their floats);
* :math:`V_{eff} = A F^{5/6}` as a function of the particle force ``F``: the
  exponent (5/6) and the per-bead prefactor ``A``, in the chain constants and in
  the material parameters :math:`\rho, E, \nu, D`;
* the energy :math:`E \propto F^{5/3}`.

The inputs are the relations ``solitary.py`` documents, with the measured
``solitary.PARTICLE_TO_CONTACT`` kept as the symbol ``p``; ``tests/test_symbolic.py``
checks every derived expression against ``solitary.py``'s numbers, so the two
cannot drift apart.

Examples
--------
>>> w = wave_relations()
>>> w.exponent, w.energy_exponent
(5/6, 5/3)
>>> w.v_eff_ratio, w.m_eff_ratio
(133/96, 18*sqrt(10)*pi/133)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from ..solitary import PARTICLE_TO_CONTACT

__all__ = ["WaveRelations", "wave_relations", "prefactor_value"]


@dataclass(frozen=True)
class WaveRelations:
    """The derived solitary-wave relations (all sympy objects).

    Attributes
    ----------
    symbols : dict
        Name -> Symbol: ``xi_m`` (peak strain), ``c`` (sound constant), ``K``
        (Hertz stiffness), ``D``, ``m`` (bead mass), ``F`` (particle force),
        ``p`` (particle / max contact force), ``rho``, ``E_r`` (reduced modulus
        E / (1 - nu^2)), ``s`` (hump coordinate), ``V_s``.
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
    prefactor: sp.Expr
    prefactor_material: sp.Expr
    stiffness: sp.Expr
    sound_constant: sp.Expr
    mass: sp.Expr
    energy_exponent: sp.Expr
    seed_effective_velocity: sp.Expr


@lru_cache(maxsize=None)
def wave_relations() -> WaveRelations:
    """Derive the relations (cached: the first call takes about 0.3 s).

    Examples
    --------
    >>> w = wave_relations()
    >>> w.effective_velocity
    133*sqrt(5)*F**(5/6)*c/(240*D**(5/4)*K**(5/6)*p**(5/6))
    """
    xi, c, K, D, m, F, p = sp.symbols("xi_m c K D m F p", positive=True)
    rho, Er = sp.symbols("rho E_r", positive=True)
    s, delta = sp.Symbol("s", real=True), sp.Symbol("delta", positive=True)
    # Nesterenko's solution as solitary.py states it: xi = xi_m cos^4(sqrt(10) x / (5 D)), s the argument.
    profile = xi * sp.cos(s) ** 4
    speed = 2 / sp.sqrt(5) * c * xi ** sp.Rational(1, 4)
    velocity = speed * profile  # bead velocity of a wave travelling at V_s: v = V_s xi
    per_s = 5 * D / sp.sqrt(10) / D  # beads per unit of s (dx / D)
    hump = (s, -sp.pi / 2, sp.pi / 2)
    momentum = sp.integrate(per_s * m * velocity, hump)
    kinetic = sp.integrate(per_s * m * velocity**2 / 2, hump)
    hertz_energy = sp.integrate(K * delta ** sp.Rational(3, 2), (delta, 0, D * profile))  # per contact
    potential = sp.integrate(per_s * hertz_energy, hump).subs(K, c**2 * m / D ** sp.Rational(5, 2))
    energy = sp.simplify(kinetic + potential)
    peak = speed * xi
    m_eff_ratio = sp.simplify(momentum**2 / (2 * energy) / m)
    v_eff_ratio = sp.simplify(2 * energy / momentum / peak)
    contact = K * D ** sp.Rational(3, 2) * xi ** sp.Rational(3, 2)
    (strain,) = sp.solve(sp.Eq(F, p * contact), xi)
    v_eff = sp.powsimp(sp.powdenest(v_eff_ratio * peak.subs(xi, strain), force=True), force=True)
    exponent = sp.simplify(F * sp.diff(sp.log(v_eff), F))
    prefactor = sp.simplify(v_eff / F**exponent)
    energy_exponent = sp.simplify(F * sp.diff(sp.log(m_eff_ratio * m * v_eff**2 / 2), F))
    # One bead kind: the seed's K_ij with R_i = R_j = D/2 and (1 - nu^2)/E = 1/E_r; c^2 = K D^(5/2) / m.
    R = D / 2
    stiffness = sp.Rational(4, 3) / (2 / Er) * sp.sqrt(R * R / (R + R))
    mass = rho * sp.pi * D**3 / 6
    sound = sp.sqrt(sp.simplify(stiffness * D ** sp.Rational(5, 2) / mass))
    prefactor_material = sp.simplify(prefactor.subs({c: sound, K: stiffness}))
    vs = sp.Symbol("V_s", positive=True)
    seed_v_eff = v_eff_ratio * (sp.sqrt(5) / 2) ** 4 * (sp.pi * rho / (2 * Er)) ** 2 * vs**5
    return WaveRelations(
        symbols={"xi_m": xi, "c": c, "K": K, "D": D, "m": m, "F": F, "p": p, "rho": rho, "E_r": Er,
                 "s": s, "V_s": vs},
        profile=profile, speed=speed, peak_velocity=peak, momentum=momentum, kinetic_energy=kinetic,
        potential_energy=potential, energy=energy, m_eff_ratio=m_eff_ratio, v_eff_ratio=v_eff_ratio,
        contact_force=contact, strain=strain, effective_velocity=v_eff, exponent=exponent,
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
