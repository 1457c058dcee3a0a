r"""Persistently exciting open-loop wrench inputs (for estimator tests and benchmarks).

A multisine per axis, :math:`u_i(t) = a_i \sum_j \sin(2\pi f_{ij} t + \varphi_{ij}) / n_f`,
with incommensurate frequencies per axis, so every parameter is excited while
the twist stays bounded (zero-mean input).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Multisine:
    """Zero-mean multisine wrench.

    Attributes:
        amplitude: Bound of the wrench per axis (6 for ISS, 3 for granite) [N, N m].
        base_frequency_hz: Lowest frequency [Hz]; axis ``i`` uses
            ``base * (1 + 0.37 i) * (1, 2.3, 4.1)``.
        seed: Seed of the phases.
    """

    amplitude: tuple[float, ...]
    base_frequency_hz: float = 0.05
    seed: int = 0

    def __call__(self, time_s: float) -> np.ndarray:
        """Wrench at ``time_s``."""
        amp = np.asarray(self.amplitude, dtype=float)
        n = amp.shape[0]
        rng = np.random.default_rng(self.seed)
        phases = rng.uniform(0, 2 * np.pi, (n, 3))
        mult = np.array([1.0, 2.3, 4.1])
        freq = self.base_frequency_hz * (1 + 0.37 * np.arange(n))[:, None] * mult[None, :]
        return amp * np.sin(2 * np.pi * freq * time_s + phases).mean(axis=1)
