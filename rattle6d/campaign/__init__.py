"""Campaigns: Monte Carlo studies of RATTLE runs over scenarios, seeds, modes and settings.

A spec (:func:`load_campaign`) is expanded into runs (:func:`plan_campaign`),
run on Dask (:func:`run_campaign`: a LocalCluster, or any scheduler by address),
recorded one row per run in ``runs.parquet`` and summarised per cell with
bootstrap intervals (:func:`summarize_campaign`).
"""

from rattle6d.campaign.driver import CampaignOutcome, run_campaign
from rattle6d.campaign.plan import CampaignPlan, Cell, RunTask, plan_campaign
from rattle6d.campaign.rows import RunStatus, row_fingerprint, summary_of
from rattle6d.campaign.spec import CampaignSpec, Mode, load_campaign
from rattle6d.campaign.store import RUNS_FILE, read_runs

__all__ = [
    "RUNS_FILE",
    "CampaignOutcome",
    "CampaignPlan",
    "CampaignSpec",
    "Cell",
    "Mode",
    "RunStatus",
    "RunTask",
    "load_campaign",
    "plan_campaign",
    "read_runs",
    "row_fingerprint",
    "run_campaign",
    "summary_of",
]
