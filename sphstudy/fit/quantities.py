"""Unit strings read with pint, CF spellings included, and the factor into a spec's
unit system.

pint reads ``s-1`` as a subtraction, so a CF string (``cm s-1``, ``g cm-3``) is turned
into pint's spelling first: each space-separated ``name<exponent>`` token becomes
``name**exponent`` and the tokens are multiplied. Anything else (``m/s``, ``us``,
``GPa``, ``m s^-1``) goes to pint as written.
"""

from __future__ import annotations

import re

import pint

from ..units import unit

__all__ = ["UnitsError", "conversion_factor", "to_pint"]

_REGISTRY = pint.UnitRegistry()
_CF_TOKEN = re.compile(r"^([A-Za-zµμ_]+)(-?\d+)$")


class UnitsError(ValueError):
    """A unit string that cannot be read, or one of the wrong dimension."""


def to_pint(text: str) -> str:
    """`text` in pint's spelling (CF exponents made explicit)."""
    tokens = text.split()
    out = []
    for token in tokens:
        match = _CF_TOKEN.match(token)
        out.append(f"{match[1]}**{match[2]}" if match else token)
    return " * ".join(out) or "1"


def _parse(text: str) -> pint.Quantity:
    try:
        return _REGISTRY.Quantity(1.0, to_pint(text))
    except Exception as exc:  # noqa: BLE001 -- pint raises many kinds on bad input
        raise UnitsError(f"cannot read units {text!r} ({exc})") from None


def conversion_factor(units: str, system: str, quantity: str) -> float:
    """What a number in `units` is multiplied by to be in the unit of `quantity`
    (``sphstudy.units``) of the unit system `system`; a `UnitsError` when `units` are
    not of that quantity's dimension."""
    target_text = unit(system, quantity)
    if units.strip() == target_text:
        return 1.0
    given, target = _parse(units), _parse(target_text)
    if given.dimensionality != target.dimensionality:
        raise UnitsError(f"units {units!r} are {given.dimensionality}, not {quantity} "
                         f"({target_text}, {target.dimensionality})")
    return float(given.to(target.units).magnitude)
