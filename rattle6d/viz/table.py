"""A run's time series as one table with units in the column names (CSV / Parquet export)."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from rattle6d.files import write_atomic
from rattle6d.viz.run_log import RunLog

#: State and input column names per mode.
_STATE_COLUMNS = {
    "granite": ("x_m", "y_m", "yaw_rad", "vx_body_mps", "vy_body_mps", "wz_body_radps"),
    "iss": (
        "x_m",
        "y_m",
        "z_m",
        "qx",
        "qy",
        "qz",
        "qw",
        "vx_body_mps",
        "vy_body_mps",
        "vz_body_mps",
        "wx_body_radps",
        "wy_body_radps",
        "wz_body_radps",
    ),
}
_INPUT_COLUMNS = {
    "granite": ("fx_body_N", "fy_body_N", "tz_body_Nm"),
    "iss": ("fx_body_N", "fy_body_N", "fz_body_N", "tx_body_Nm", "ty_body_Nm", "tz_body_Nm"),
}
_PARAMETER_UNITS = {"m": "kg", "cx": "m", "cy": "m", "cz": "m"}


def parameter_unit(name: str) -> str:
    """SI unit of a named inertial parameter."""
    return _PARAMETER_UNITS.get(name, "kgm2")


def run_table(log: RunLog) -> dict[str, np.ndarray]:
    """Column name -> values (one row per control step) of a run log.

    Columns: ``t_s``; the true and measured state (``true_x_m``, ``meas_x_m``, ...);
    the commanded wrench (``cmd_fx_body_N``, ...); per estimated parameter its
    estimate, std and truth (``est_m_kg``, ``std_m_kg``, ``true_m_kg``); ``gamma``.
    """
    cols: dict[str, np.ndarray] = {"t_s": log.t_s}
    for prefix, arr in (("true", log.x_true), ("meas", log.x_meas)):
        for j, name in enumerate(_STATE_COLUMNS[log.mode]):
            cols[f"{prefix}_{name}"] = arr[:, j]
    for j, name in enumerate(_INPUT_COLUMNS[log.mode]):
        cols[f"cmd_{name}"] = log.u_cmd[:, j]
    for j, name in enumerate(log.param_names):
        unit = parameter_unit(name)
        cols[f"est_{name}_{unit}"] = log.theta_est[:, j]
        cols[f"std_{name}_{unit}"] = log.theta_std[:, j]
        cols[f"true_{name}_{unit}"] = log.theta_true[:, j]
    cols["gamma"] = log.gamma
    return cols


def write_table(log: RunLog, path: Path | str, fmt: str) -> Path:
    """Write :func:`run_table` as ``csv`` or ``parquet`` (atomically)."""
    cols = run_table(log)
    if fmt == "csv":
        text = io.StringIO()
        writer = csv.writer(text)
        writer.writerow(cols)
        writer.writerows(zip(*(np.asarray(v).tolist() for v in cols.values()), strict=True))
        data = text.getvalue().encode()
        return write_atomic(path, lambda f: f.write(data))
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({k: np.asarray(v, dtype=float) for k, v in cols.items()})
    table = table.replace_schema_metadata({"scenario": log.scenario_name, "mode": log.mode})
    return write_atomic(path, lambda f: pq.write_table(table, f))
