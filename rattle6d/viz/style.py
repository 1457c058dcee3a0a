"""Colours and axis labels shared by the figures (the paper's conventions).

Information-aware runs in red, plain (gamma = 0) runs in blue, ground truth in
black (paper Fig. "params"); parameter names carry their SI units.
"""

from __future__ import annotations

INFO_COLOR = "tab:red"
NOMINAL_COLOR = "tab:blue"
TRUTH_COLOR = "black"

_UNITS = {"m": "kg", "alpha": "-"}
for _n in ("cx", "cy", "cz"):
    _UNITS[_n] = "m"
for _n in ("mcx", "mcy", "mcz"):
    _UNITS[_n] = "kg m"
for _n in ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"):
    _UNITS[_n] = _UNITS[_n + "_O"] = "kg m$^2$"

_SQUARED = {
    "kg": "kg$^2$",
    "m": "m$^2$",
    "kg m": "kg$^2$ m$^2$",
    "kg m$^2$": "kg$^2$ m$^4$",
    "-": "-",
}


def parameter_unit(name: str) -> str:
    """SI unit of a parameter name (``m`` kg, ``cx`` m, ``Izz`` kg m^2, ``mcx`` kg m)."""
    return _UNITS.get(name, "-")


def parameter_label(name: str, prefix: str = "") -> str:
    """Axis label ``"<prefix>name [unit]"``."""
    return f"{prefix}{name} [{parameter_unit(name)}]"


def variance_label(name: str, prefix: str = "") -> str:
    """Axis label of a variance: ``"<prefix>var name [unit^2]"``."""
    return f"{prefix}var {name} [{_SQUARED[parameter_unit(name)]}]"
