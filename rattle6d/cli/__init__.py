"""The ``rattle6d`` command line: :func:`main` (in :mod:`rattle6d.cli.command`) and its subcommands.

Nothing is imported here, so the console script (:mod:`rattle6d.cli.entry`) can
take charge of Ctrl-C before the subcommands load.
"""

__all__ = ["build_parser", "main"]


def __getattr__(name: str):
    if name in __all__:
        from rattle6d.cli import command as module

        return getattr(module, name)
    raise AttributeError(f"module 'rattle6d.cli' has no attribute {name!r}")
