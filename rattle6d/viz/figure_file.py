"""Writing a Matplotlib figure: format from the file's extension, atomic, nothing clipped.

``.pdf`` and ``.svg`` are vector (for a paper), ``.png`` is rendered at
:data:`PNG_DPI`. Figures are saved with a tight bounding box; PDF and SVG carry
no timestamp, so the same figure gives the same bytes. The file is written
atomically (temporary file + ``os.replace``) and the figure closed.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from rattle6d.viz._atomic import VizError, write_atomic

#: Resolution of PNG output [dots per inch].
PNG_DPI = 200
#: Figure formats, by file extension.
FIGURE_FORMATS = ("pdf", "svg", "png")


def figure_format(path: Path | str) -> str:
    """The output format named by a file's extension (``pdf``, ``svg`` or ``png``).

    Args:
        path: Figure file (the extension's case is ignored).

    Returns:
        The format name.

    Raises:
        VizError: Any other extension, or none.
    """
    ext = Path(path).suffix.lower().removeprefix(".")
    if ext not in FIGURE_FORMATS:
        allowed = ", ".join(f".{f}" for f in FIGURE_FORMATS)
        got = f".{ext}" if ext else "no extension"
        raise VizError(f"{path}: figure file must end in {allowed}, got {got}")
    return ext


def _save_options(fmt: str) -> dict:
    options: dict = {"format": fmt, "bbox_inches": "tight", "pad_inches": 0.04}
    if fmt == "png":
        options["dpi"] = PNG_DPI
    elif fmt == "pdf":
        options["metadata"] = {"CreationDate": None, "ModDate": None}
    else:
        options["metadata"] = {"Date": None}
    return options


def save_figure(fig: Figure, path: Path | str) -> Path:
    """Write a figure atomically in the format of the file's extension, then close it.

    Args:
        fig: The figure.
        path: Target file (``.pdf``, ``.svg`` or ``.png``).

    Returns:
        The path.

    Raises:
        VizError: Unsupported extension (nothing is written) or unwritable folder.
    """
    try:
        options = _save_options(figure_format(path))
        with matplotlib.rc_context({"svg.hashsalt": "rattle6d"}):
            return write_atomic(path, lambda f: fig.savefig(f, **options))
    finally:
        plt.close(fig)


def write_figure(build: Callable[[], Figure], path: Path | str) -> Path:
    """Check the extension first, then build the figure and save it (:func:`save_figure`)."""
    figure_format(path)
    return save_figure(build(), path)
