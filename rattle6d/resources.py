"""The shipped URDF files and scenarios, found the same way from a wheel and from a checkout.

An installed rattle6d (wheel or ``pip install -e .``) carries the repository's
top-level ``urdf/`` and ``scenarios/`` folders as the package data
``rattle6d/data/urdf`` and ``rattle6d/data/scenarios`` (see ``setup.py``); a
source checkout put on ``PYTHONPATH`` without installing uses the top-level
folders themselves. Scenarios can then be named instead of given as paths:
``scenario_path("granite_payload")`` is the shipped ``granite_payload.toml``.
"""

from __future__ import annotations

import importlib.resources
import tomllib
from pathlib import Path

from rattle6d.exceptions import Rattle6dError, ScenarioError

_DATA_PACKAGE = "rattle6d.data"
_CHECKOUT = Path(__file__).resolve().parents[1]
_SUFFIX = ".toml"


def _shipped_folder(name: str) -> Path:
    """The folder ``name`` of the package data, else of the source checkout."""
    installed = importlib.resources.files(_DATA_PACKAGE) / name
    if installed.is_dir():
        if not isinstance(installed, Path):
            raise Rattle6dError(
                f"rattle6d's {name}/ folder is inside an archive "
                f"({installed}); install rattle6d unzipped (pip install)"
            )
        return installed
    checkout = _CHECKOUT / name
    if checkout.is_dir():
        return checkout
    raise Rattle6dError(
        f"rattle6d's shipped {name}/ folder is missing (looked in "
        f"{installed} and {checkout}); reinstall rattle6d"
    )


def urdf_dir() -> Path:
    """Folder of the shipped URDF files (``astrobee.urdf``, payloads, carriage)."""
    return _shipped_folder("urdf")


def scenarios_dir() -> Path:
    """Folder of the shipped scenario files (with the NASA zone files in ``zones/``)."""
    return _shipped_folder("scenarios")


def campaigns_dir() -> Path:
    """Folder of the shipped campaign specs (``scenarios/campaigns``)."""
    return scenarios_dir() / "campaigns"


def shipped_scenario_names() -> tuple[str, ...]:
    """Names of the shipped scenarios (file stems), sorted."""
    return tuple(sorted(p.stem for p in scenarios_dir().glob(f"*{_SUFFIX}")))


def shipped_scenarios() -> tuple[tuple[str, str], ...]:
    """(name, one-line description) of every shipped scenario, sorted by name.

    The description is the TOML's top-level ``description`` (empty if absent).

    Raises:
        ScenarioError: A shipped file is not valid TOML.
    """
    out = []
    for name in shipped_scenario_names():
        path = scenarios_dir() / f"{name}{_SUFFIX}"
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
            raise ScenarioError(f"{path}: shipped scenario unreadable ({err})") from None
        description = data.get("description", "")
        out.append((name, " ".join(str(description).split())))
    return tuple(out)


def scenario_path(name_or_path: Path | str) -> Path:
    """The scenario file meant by a path or by the name of a shipped scenario.

    Args:
        name_or_path: An existing file (used as it is), or a shipped scenario's name
            with or without ``.toml`` (``"granite_payload"``, ``"granite_payload.toml"``).

    Returns:
        The path of the file.

    Raises:
        ScenarioError: Neither an existing file nor a shipped scenario; the message
            lists the shipped names.
    """
    path = Path(name_or_path)
    if path.is_file():
        return path
    if len(path.parts) == 1:
        name = path.name.removesuffix(_SUFFIX)
        shipped = scenarios_dir() / f"{name}{_SUFFIX}"
        if name and shipped.is_file():
            return shipped
    names = ", ".join(shipped_scenario_names())
    if len(path.parts) == 1:
        raise ScenarioError(
            f"{path}: scenario file not found and no shipped scenario of that "
            f"name (give a TOML file or one of: {names})"
        )
    raise ScenarioError(
        f"{path}: scenario file not found (give a TOML file or a shipped scenario: {names})"
    )


def campaign_path(name_or_path: Path | str) -> Path:
    """The campaign spec meant by a path or by the name of a shipped campaign.

    Args:
        name_or_path: An existing file, or a shipped campaign's name with or without
            ``.toml`` (``"granite_gamma"``).

    Raises:
        CampaignError: Neither; the message lists the shipped campaigns.
    """
    from rattle6d.exceptions import CampaignError

    path = Path(name_or_path)
    if path.is_file():
        return path
    folder = campaigns_dir()
    if len(path.parts) == 1:
        shipped = folder / f"{path.name.removesuffix(_SUFFIX)}{_SUFFIX}"
        if path.name and shipped.is_file():
            return shipped
    names = ", ".join(sorted(p.stem for p in folder.glob(f"*{_SUFFIX}"))) or "none"
    raise CampaignError(
        f"{path}: campaign file not found (give a TOML file or a shipped campaign: {names})"
    )
