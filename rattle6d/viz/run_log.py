"""RunLog: the arrays one RATTLE run leaves behind (the contract between loop and viz).

The loop fills a :class:`RunLog` with plain NumPy arrays and saves it as
``log.npz`` in the run folder; the plots, the meshcat scene and the live viewer
read nothing else. Times are in [s], positions in [m] in the world frame (ISS
frame for ``iss``, table frame with z = 0 for ``granite``), wrenches in [N] and
[N m] in the body frame at CM0, parameters in SI units of their names.
"""

from __future__ import annotations

import dataclasses
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rattle6d.model.mode import mode_spec
from rattle6d.viz._atomic import VizError, write_atomic

#: State and input sizes per mode (layouts of :class:`FreeFlyerDynamics`).
STATE_SIZES = {"iss": 13, "granite": 6}
INPUT_SIZES = {"iss": 6, "granite": 3}

#: Bumped when the NPZ layout changes incompatibly.
FORMAT_VERSION = 1

_ARRAYS = (
    "t_s",
    "x_true",
    "x_meas",
    "u_cmd",
    "theta_true",
    "theta_est",
    "theta_std",
    "global_plan_positions",
    "global_waypoints",
    "local_plans",
    "local_plan_t0_s",
    "gamma",
)


@dataclass(frozen=True, eq=False)
class RunLog:
    """Time histories of one closed-loop run (all arrays float64, validated on construction).

    Attributes:
        mode: ``"iss"`` (6-DOF) or ``"granite"`` (3-DOF table).
        scenario_name: Name of the scenario run.
        param_names: Names of the estimated parameters, length P (e.g. ``m, cx, cy, Izz``).
        t_s: Sample times, shape (K,) [s], non-decreasing (K = 0 is allowed: a run that
            failed before its first step still gets a log and figures).
        x_true: Truth state of CM0, shape (K, nx): iss ``[p(3), q_xyzw(4), v_body(3),
            w_body(3)]``, granite ``[x, y, yaw, vx_body, vy_body, wz]``; non-finite rows
            (a diverged simulation) are kept and skipped by the figures.
        x_meas: Measured state, shape (K, nx); rows of NaN for dropouts.
        u_cmd: Commanded body wrench at CM0, shape (K, nu).
        theta_true: Truth parameter values, shape (K, P) (steps at a payload swap).
        theta_est: Estimated parameters, shape (K, P).
        theta_std: Estimated 1-sigma standard deviation, shape (K, P).
        global_plan_positions: Global plan positions, shape (M, 3) [m].
        global_waypoints: Waypoints handed to the local planner, shape (W, 3) [m].
        local_plans: Positions of each local plan, shape (L, N + 1, 3) [m].
        local_plan_t0_s: Start time of each local plan, shape (L,) [s].
        info_aware: Whether the information term was on (paper Eq. 9, gamma > 0).
        gamma: Information weight gamma of the schedule at each sample, shape (K,).
    """

    mode: str
    scenario_name: str
    param_names: tuple[str, ...]
    t_s: np.ndarray
    x_true: np.ndarray
    x_meas: np.ndarray
    u_cmd: np.ndarray
    theta_true: np.ndarray
    theta_est: np.ndarray
    theta_std: np.ndarray
    global_plan_positions: np.ndarray
    global_waypoints: np.ndarray
    local_plans: np.ndarray
    local_plan_t0_s: np.ndarray
    info_aware: bool
    gamma: np.ndarray

    @property
    def spec(self):
        """The :class:`~rattle6d.model.mode.ModeSpec` of :attr:`mode`."""
        return mode_spec(self.mode)

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", getattr(self.mode, "name", self.mode))
        if self.mode not in STATE_SIZES:
            raise VizError(f"RunLog.mode must be one of {sorted(STATE_SIZES)}, got {self.mode!r}")
        names = tuple(str(n) for n in self.param_names)
        object.__setattr__(self, "param_names", names)
        object.__setattr__(self, "scenario_name", str(self.scenario_name))
        object.__setattr__(self, "info_aware", bool(self.info_aware))
        for key in _ARRAYS:
            try:
                arr = np.array(getattr(self, key), dtype=float)
            except (TypeError, ValueError) as err:
                raise VizError(f"RunLog.{key} must be numeric, got {err}") from None
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)
        self._check_shapes()

    def _check_shapes(self) -> None:
        k, p = self.t_s.shape[0] if self.t_s.ndim == 1 else -1, len(self.param_names)
        nx, nu = STATE_SIZES[self.mode], INPUT_SIZES[self.mode]
        n_local = self.local_plans.shape[0] if self.local_plans.ndim == 3 else -1
        expected = {
            "t_s": (k,),
            "x_true": (k, nx),
            "x_meas": (k, nx),
            "u_cmd": (k, nu),
            "theta_true": (k, p),
            "theta_est": (k, p),
            "theta_std": (k, p),
            "gamma": (k,),
            "local_plan_t0_s": (n_local,),
        }
        if k < 0:
            raise VizError(f"RunLog.t_s must have shape (K,), got {self.t_s.shape}")
        for key, shape in expected.items():
            got = getattr(self, key).shape
            if got != shape:
                raise VizError(
                    f"RunLog.{key} must have shape {shape} for mode {self.mode!r} "
                    f"(K={k}, P={p}), got {got}"
                )
        for key in ("global_plan_positions", "global_waypoints"):
            a = getattr(self, key)
            if a.ndim != 2 or a.shape[1] != 3:
                raise VizError(f"RunLog.{key} must have shape (n, 3), got {a.shape}")
        if self.local_plans.ndim != 3 or self.local_plans.shape[2] != 3:
            raise VizError(
                f"RunLog.local_plans must have shape (L, N+1, 3), got {self.local_plans.shape}"
            )
        if not np.all(np.isfinite(self.t_s)) or np.any(np.diff(self.t_s) < 0):
            raise VizError("RunLog.t_s must be finite and non-decreasing")

    # -- views ---------------------------------------------------------------------------

    @property
    def valid_rows(self) -> np.ndarray:
        """Mask of the samples whose truth state is finite (a diverged run may end in NaN)."""
        return np.all(np.isfinite(self.x_true), axis=1)

    @property
    def positions_true_m(self) -> np.ndarray:
        """Truth positions of CM0, shape (K, 3) [m] (z = 0 in granite mode)."""
        if not self.spec.planar:
            return self.x_true[:, :3].copy()
        return np.column_stack([self.x_true[:, :2], np.zeros(len(self.t_s))])

    @property
    def final(self) -> dict[str, dict[str, float]]:
        """Final estimate, std and truth keyed by parameter name (summary.json shape)."""
        if len(self.t_s) == 0:
            return {
                key: dict.fromkeys(self.param_names, float("nan"))
                for key in ("theta_est", "theta_std", "theta_true")
            }
        return {
            key: dict(zip(self.param_names, map(float, getattr(self, key)[-1]), strict=True))
            for key in ("theta_est", "theta_std", "theta_true")
        }

    # -- files ---------------------------------------------------------------------------

    def save_npz(self, path: Path | str) -> Path:
        """Save to ``path`` (``.npz``, uncompressed) atomically: temp file + ``os.replace``.

        Args:
            path: Target file.

        Returns:
            The target path.
        """
        payload: dict[str, np.ndarray] = {key: getattr(self, key) for key in _ARRAYS}
        payload.update(
            format_version=np.array(FORMAT_VERSION),
            mode=np.array(self.mode),
            scenario_name=np.array(self.scenario_name),
            param_names=np.array(self.param_names, dtype=np.str_).reshape(-1),
            info_aware=np.array(self.info_aware),
        )
        return write_atomic(path, lambda f: np.savez(f, **payload))

    @classmethod
    def load_npz(cls, path: Path | str) -> RunLog:
        """Read a file written by :meth:`save_npz`.

        Args:
            path: ``log.npz`` file.

        Returns:
            The run log.

        Raises:
            VizError: The file is missing, not an NPZ, from another format version or
                missing a field.
        """
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except FileNotFoundError:
            raise VizError(f"{path}: run log not found") from None
        except (OSError, ValueError, zipfile.BadZipFile) as err:
            raise VizError(f"{path}: not a run log NPZ file ({err})") from None
        version = int(arrays.get("format_version", -1))
        if version != FORMAT_VERSION:
            raise VizError(
                f"{path}: run log format_version must be {FORMAT_VERSION}, got {version}"
            )
        fields = [f.name for f in dataclasses.fields(cls)]
        missing = [f for f in fields if f not in arrays]
        if missing:
            raise VizError(f"{path}: run log lacks {', '.join(missing)}")
        return cls(
            mode=str(arrays["mode"]),
            scenario_name=str(arrays["scenario_name"]),
            param_names=tuple(str(n) for n in arrays["param_names"]),
            info_aware=bool(arrays["info_aware"]),
            **{key: arrays[key] for key in _ARRAYS},
        )
