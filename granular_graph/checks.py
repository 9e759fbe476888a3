"""The one input-validation layer: every number and name that enters from a file, the CLI or the API.

Contract
--------
* Each check returns the value converted (a ``float``, an ``int`` or the name itself) or raises
  one :class:`~granular_graph.errors.GranularGraphError` subclass (``error=``, default the base
  class) whose one-line message names where the value was read, its key, what is valid (the
  range and the unit) and what was given::

      material 'x': density must be a finite number in [1, 1e5] (kg/m^3), got '7800' (str)

* A number is a real number that is not a ``bool`` (``True`` is not a 1 m bead) and not a
  string (``"7800"`` is not taken as 7800): ``int``, ``float``, numpy scalars, fractions.  It
  must be finite (an ``int`` too large for a float is not).  An integer is an integral number
  that is not a ``bool``; ``10.0`` is not an integer.
* The checks never raise ``TypeError``, ``ValueError`` (other than the
  :class:`GranularGraphError` subclass), ``OverflowError`` or ``ZeroDivisionError``.

Where it is used: :class:`~granular_graph.materials.Material` and
:class:`~granular_graph.materials.Bead` (physical ranges), :func:`granular_graph.network.validate`
(positions, chain lengths, excitation, exit ``r``, node ids, ``length_rtol``),
:func:`~granular_graph.network.check_excitation` (``propagate``, ``resolve_excitation``, the DEM,
scene files), the builders' counts and angles, and :func:`~granular_graph.propagation.propagate`'s
tolerances.

Examples
--------
>>> finite_number("material 'x'", "density", 7800, unit="kg/m^3", low=1.0, high=1e5)
7800.0
>>> positive("propagate", "amplitude", True, unit="N")
Traceback (most recent call last):
...
granular_graph.errors.GranularGraphError: propagate: amplitude must be a finite number > 0 (N), got True (bool)
>>> integer("", "levels", 2.0, low=1)
Traceback (most recent call last):
...
granular_graph.errors.GranularGraphError: levels must be an integer >= 1, got 2.0 (float)
"""

from __future__ import annotations

import math
import numbers

from .errors import GranularGraphError

__all__ = [
    "flag",
    "is_number",
    "is_integer",
    "describe_range",
    "finite_number",
    "positive",
    "integer",
    "name",
    "node_id",
]


def is_number(value) -> bool:
    """Whether ``value`` is a real number that is not a bool (finite or not)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def is_integer(value) -> bool:
    """Whether ``value`` is an integral number that is not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _fmt(x) -> str:
    """A bound as a reader types it: ``1e5``, ``1e-6``, ``0.5``, ``90``."""
    mantissa, exponent = f"{x:.12e}".split("e")
    if -3 <= int(exponent) < 3:
        return f"{x:.12g}"
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


def describe_range(low=None, high=None, inclusive=(True, True)) -> str:
    """The valid range in words: ``'> 0'``, ``'>= 0'``, ``'<= 1'``, ``'in [1, 1e5]'``, ``'in (-1, 0.5)'``.

    Examples
    --------
    >>> describe_range(0.0, None, (False, True)), describe_range(-1.0, 0.5, (False, False))
    ('> 0', 'in (-1, 0.5)')
    """
    lo_in, hi_in = inclusive
    if low is not None and high is not None:
        return f"in {'[' if lo_in else '('}{_fmt(low)}, {_fmt(high)}{']' if hi_in else ')'}"
    if low is not None:
        return f"{'>=' if lo_in else '>'} {_fmt(low)}"
    if high is not None:
        return f"{'<=' if hi_in else '<'} {_fmt(high)}"
    return ""


def _got(value, kind=is_number) -> str:
    """``got <repr>``, with the type named when the value is not of the kind asked (a str, a bool, None)."""
    text = repr(value)
    if len(text) > 80:
        text = text[:77] + "..."
    return f"got {text}" if kind(value) else f"got {text} ({type(value).__name__})"


def _prefix(where: str) -> str:
    return f"{where}: " if where else ""


def finite_number(where: str, key: str, value, *, unit: str = "", low=None, high=None,
                  inclusive=(True, True), error=GranularGraphError) -> float:
    """``value`` as a float, if it is a finite real number (not a bool or a string) within the range.

    Parameters
    ----------
    where : str
        The owner named first in the message (``"source 's'"``, ``"propagate"``); may be empty.
    key : str
        The key or argument name.
    unit : str
        The unit, printed in parentheses after the range (empty: dimensionless).
    low, high : float, optional
        The bounds; None is unbounded on that side.
    inclusive : (bool, bool)
        Whether ``low`` and ``high`` themselves are valid.
    error : type
        The :class:`GranularGraphError` subclass raised.

    Examples
    --------
    >>> finite_number("material 'x'", "poisson_ratio", 0.5, low=-1.0, high=0.5, inclusive=(False, False))
    Traceback (most recent call last):
    ...
    granular_graph.errors.GranularGraphError: material 'x': poisson_ratio must be a finite number in (-1, 0.5), got 0.5
    """
    v = math.nan
    if type(value) is float:  # the common case, without the ABC checks (a bool is never a float)
        v = value
    elif is_number(value):
        try:
            v = float(value)
        except (OverflowError, ValueError, TypeError):  # an int beyond the float range
            v = math.nan
    ok = math.isfinite(v)
    if ok and low is not None:
        ok = v >= low if inclusive[0] else v > low
    if ok and high is not None:
        ok = v <= high if inclusive[1] else v < high
    if not ok:
        rng = describe_range(low, high, inclusive)
        units = f" ({unit})" if unit else ""
        raise error(f"{_prefix(where)}{key} must be a finite number{' ' + rng if rng else ''}{units}, {_got(value)}")
    return v


def positive(where: str, key: str, value, *, unit: str = "", allow_zero: bool = False,
             error=GranularGraphError) -> float:
    """``value`` as a float, if it is a finite number > 0 (>= 0 with ``allow_zero``).

    Examples
    --------
    >>> positive("source 's'", "time", -1.0, unit="s", allow_zero=True)
    Traceback (most recent call last):
    ...
    granular_graph.errors.GranularGraphError: source 's': time must be a finite number >= 0 (s), got -1.0
    """
    return finite_number(where, key, value, unit=unit, low=0.0, inclusive=(allow_zero, True), error=error)


def integer(where: str, key: str, value, *, low=None, high=None, error=GranularGraphError) -> int:
    """``value`` as an int, if it is an integer (not a bool, not ``10.0``) in ``[low, high]``.

    Examples
    --------
    >>> integer("", "n_beads", -1, low=0)
    Traceback (most recent call last):
    ...
    granular_graph.errors.GranularGraphError: n_beads must be an integer >= 0, got -1
    """
    ok = is_integer(value) and (low is None or value >= low) and (high is None or value <= high)
    if not ok:
        rng = describe_range(low, high)
        raise error(f"{_prefix(where)}{key} must be an integer{' ' + rng if rng else ''}, {_got(value, is_integer)}")
    return int(value)


def name(where: str, key: str, value, *, error=GranularGraphError) -> str:
    """``value`` if it is a string (a material's name, a preset, a builder).

    Examples
    --------
    >>> name("material", "name", ["steel"])
    Traceback (most recent call last):
    ...
    granular_graph.errors.GranularGraphError: material: name must be a string, got ['steel'] (list)
    """
    if not isinstance(value, str):
        raise error(f"{_prefix(where)}{key} must be a string, {_got(value, lambda v: False)}")
    return value


def node_id(where: str, value, *, error=GranularGraphError):
    """``value`` if it is a valid node id: a string, or an integer (not a bool).

    Ids print as strings in every output (``str(id)``), so an id must print as itself: a list, a
    table, a float (``1.0`` would print as ``'1.0'`` and compare equal to ``1``), a bool or
    None is refused.

    Examples
    --------
    >>> node_id("nodes[0].id", ("a", 1))
    Traceback (most recent call last):
    ...
    granular_graph.errors.GranularGraphError: nodes[0].id must be a string (or an integer), got ('a', 1) (tuple)
    """
    def ok(v):
        return isinstance(v, str) or is_integer(v)

    if not ok(value):
        raise error(f"{where} must be a string (or an integer), {_got(value, ok)}")
    return value


def flag(where: str, key: str, value, *, error=GranularGraphError) -> bool:
    """``value`` if it is a bool: ``"false"``, ``0`` or ``None`` are not taken for a yes or a no.

    Examples
    --------
    >>> flag("focusing", "multi_source", "false")
    Traceback (most recent call last):
    ...
    granular_graph.errors.GranularGraphError: focusing: multi_source must be true or false, got 'false' (str)
    """
    if not isinstance(value, bool):
        raise error(f"{_prefix(where)}{key} must be true or false, {_got(value, lambda v: False)}")
    return value
