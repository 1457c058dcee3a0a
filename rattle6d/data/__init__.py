"""Shipped data of an installed rattle6d: ``urdf/`` and ``scenarios/`` (with ``zones/``).

The repository keeps both folders at its top level; the build (``setup.py``) maps
them into this package, so a wheel carries them as ``rattle6d/data/urdf`` and
``rattle6d/data/scenarios``. Find them with :mod:`rattle6d.resources`, which
also falls back to the top-level folders of a source checkout.
"""
