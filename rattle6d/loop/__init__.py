"""The RATTLE closed loop: component factory, timeline, run result, entry point :func:`run`.

``run`` and ``RunResult`` load on first use, so the scenario layer can import
the loop's settings (:mod:`rattle6d.loop.settings`) without loading the loop.
"""

__all__ = ["RunResult", "run"]


def __getattr__(name: str):
    if name in __all__:
        from rattle6d.loop import api

        return getattr(api, name)
    raise AttributeError(f"module 'rattle6d.loop' has no attribute {name!r}")
