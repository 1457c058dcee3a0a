"""Build configuration beyond pyproject.toml: the top-level data folders become package data.

The repository keeps ``urdf/`` and ``scenarios/`` (with ``scenarios/zones/`` and the
campaign specs in ``scenarios/campaigns/``) at its top level; the wheel carries them as
``rattle6d/data/urdf`` and ``rattle6d/data/scenarios`` (found at run time by
``rattle6d.resources``). The code packages are discovered, so a new subpackage needs no entry here.
"""

from setuptools import find_packages, setup

#: Package name -> (folder of the repository, files it carries).
DATA_PACKAGES = {
    "rattle6d.data.urdf": ("urdf", ["*.urdf"]),
    "rattle6d.data.scenarios": ("scenarios", ["*.toml"]),
    "rattle6d.data.scenarios.zones": ("scenarios/zones", ["*.json"]),
    "rattle6d.data.scenarios.campaigns": ("scenarios/campaigns", ["*.toml"]),
}

setup(
    packages=[*find_packages(include=["rattle6d", "rattle6d.*"]), *DATA_PACKAGES],
    package_dir={name: folder for name, (folder, _) in DATA_PACKAGES.items()},
    package_data={name: files for name, (_, files) in DATA_PACKAGES.items()},
)
