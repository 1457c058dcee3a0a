"""``rattle6d campaign``: a Monte Carlo campaign on Dask, resumable, summarised per cell."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

from rattle6d.cli.args import add_set_option, nonnegative_int, positive_int, scheduler_address


def add_campaign_parser(sub) -> None:
    """Register ``campaign``."""
    c = sub.add_parser(
        "campaign",
        help="runs over scenarios x settings grid x seeds x modes on Dask (resumable)",
        description="Run a campaign (a TOML spec and/or the flags below) on a local Dask "
        "cluster or, with --scheduler, on any Dask cluster; rows go to OUT/runs.parquet, "
        "the per-cell summary to OUT/summary.json and the figure. Run the same command "
        "again to resume: recorded runs are skipped.",
    )
    c.add_argument("spec", nargs="?", help="campaign spec: a shipped name or a TOML file")
    c.add_argument(
        "--scenario", action="append", default=[], help="scenario (repeatable; replaces the spec's)"
    )
    c.add_argument("--seeds", type=positive_int, default=None, help="number of seeds")
    c.add_argument("--first-seed", type=nonnegative_int, default=0)
    c.add_argument("--modes", type=_modes, default=None, help="info, nominal or info,nominal")
    add_set_option(c)
    c.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="SECTION.KEY=[V1, V2]",
        help="a grid axis (repeatable), e.g. --grid 'local_planner.gamma.gamma0=[0, 5, 15]'",
    )
    c.add_argument("--out", type=Path, default=None, help="folder (runs/campaign-<name>)")
    c.add_argument("--workers", type=positive_int, default=None, help="local workers (CPUs)")
    c.add_argument(
        "--scheduler",
        type=scheduler_address,
        default=None,
        metavar="tcp://HOST:PORT",
        help="run on this Dask scheduler's workers instead of a local cluster",
    )
    c.add_argument("--fresh", action="store_true", help="forget the recorded runs")
    c.add_argument("--retry-failed", action="store_true", help="run failed runs again")
    c.add_argument("--save-runs", action="store_true", help="also write OUT/runs/<run id>/")
    c.add_argument("--figure", type=Path, default=None, help="figure file (OUT/summary.png)")
    c.add_argument("--quiet", action="store_true", help="no progress")
    c.set_defaults(func=campaign_command)


def _modes(text: str):
    from rattle6d.campaign import Mode

    names = [m.strip() for m in text.split(",") if m.strip()]
    allowed = [m.value for m in Mode]
    if not names or any(n not in allowed for n in names) or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"must be info, nominal or info,nominal, got {text!r}")
    return tuple(Mode(n) for n in names)


def campaign_spec(args: argparse.Namespace):
    """The spec of the file (if any) with the command line's changes."""
    from rattle6d.campaign import CampaignSpec, load_campaign
    from rattle6d.campaign.spec import resolve_scenario
    from rattle6d.exceptions import CampaignError
    from rattle6d.scenario.overrides import parse_override

    scenarios = tuple(resolve_scenario(s) for s in args.scenario)
    if args.spec is not None:
        spec = load_campaign(args.spec)
    elif scenarios:
        spec = CampaignSpec(f"{Path(scenarios[0]).stem}-campaign", scenarios, (0,))
    else:
        raise CampaignError("give a campaign spec or at least one --scenario")
    changes: dict = {"overrides": (*spec.overrides, *args.set)}
    if scenarios:
        changes["scenarios"] = scenarios
    if args.seeds is not None:
        changes["seeds"] = tuple(range(args.first_seed, args.first_seed + args.seeds))
    if args.modes is not None:
        changes["modes"] = args.modes
    axes = list(spec.grid)
    for text in args.grid:
        key, value = parse_override(text)
        if not isinstance(value, list) or not value:
            raise CampaignError(f"--grid {text!r} must give a list of values, e.g. KEY=[1, 2]")
        axes.append((".".join(key), tuple(value)))
    changes["grid"] = tuple(axes)
    changes["save_runs"] = spec.save_runs or args.save_runs
    return replace(spec, **changes)


def campaign_command(args: argparse.Namespace) -> int:
    """Run the campaign, write the summary and the figure; 0 unless a run failed."""
    from rattle6d.campaign import plan_campaign, run_campaign
    from rattle6d.campaign.figures import plot_campaign
    from rattle6d.campaign.stats import summarize_campaign
    from rattle6d.cli.campaign_progress import CampaignProgress
    from rattle6d.files import output_folder, write_json_atomic
    from rattle6d.viz.figure_file import figure_format

    spec = campaign_spec(args)
    out = output_folder(args.out or Path("runs") / f"campaign-{spec.name}")
    figure = args.figure or out / "summary.png"
    figure_format(figure)
    plan = plan_campaign(spec, log_root=out / "runs")
    where = args.scheduler or f"LocalCluster, {args.workers or 'one per CPU'} workers"
    progress = CampaignProgress(spec.name, where, quiet=args.quiet)
    try:
        outcome = run_campaign(
            plan,
            out,
            scheduler=args.scheduler,
            workers=args.workers,
            fresh=args.fresh,
            retry_failed=args.retry_failed,
            progress=progress,
            on_start=progress.start,
        )
    except KeyboardInterrupt:
        progress.close()
        print(f"{_recorded(out)}; run the same command to resume", file=sys.stderr)
        raise
    progress.close()
    if not outcome.executed and not args.quiet:
        print(f"all {outcome.skipped} runs already recorded in {outcome.path}", file=sys.stderr)
    summary = summarize_campaign(plan, outcome.rows)
    write_json_atomic(out / "summary.json", summary)
    plot_campaign(summary, figure)
    print_campaign(summary)
    print(f"wrote {out}/runs.parquet ({len(outcome.rows)} rows), summary.json, {figure.name}")
    if outcome.failed:
        print(f"{outcome.failed} of {len(outcome.rows)} runs failed", file=sys.stderr)
    return 1 if outcome.failed else 0


def _recorded(out: Path) -> str:
    """``N runs recorded in OUT/runs.parquet`` (what an interruption left)."""
    from rattle6d.campaign import RUNS_FILE, read_runs

    path = out / RUNS_FILE
    n = len(read_runs(path)) if path.is_file() else 0
    return f"{n} runs recorded in {path}"


def print_campaign(summary: dict) -> None:
    """Per group: runs, goal reached, failures, and each change with its interval."""
    labels = {g["cell"]: g["label"] for g in summary["groups"]}
    for g in summary["groups"]:
        head = (
            f"[{g['label']}] {g['scenario']} {g['mode']}: {g['recorded']}/{g['runs']} runs, "
            f"{g['reached']} reached, {g['failed']} failed"
        )
        print(head)
        entries = g["change_pct"] or g["metrics"]
        field = "value" if g["change_pct"] else "mean"
        unit = " %" if g["change_pct"] else ""
        cells = []
        for metric, e in entries.items():
            if metric.startswith("error/"):
                continue
            lo, hi = e["ci95"]
            signed = bool(g["change_pct"])
            cells.append(
                f"{_name(metric)} {_num(e[field], signed)}{unit} "
                f"[{_num(lo, signed)}, {_num(hi, signed)}]"
            )
        if g["change_pct"]:
            ref = g["compared_to"]
            other = "nominal" if ref["cell"] == g["cell"] else f"[{labels[ref['cell']]}]"
            print(f"    vs {other}: " + "; ".join(cells))
        elif cells:
            print("    means: " + "; ".join(cells))


def _name(metric: str) -> str:
    kind, _, param = metric.partition("/")
    return {"variance": f"var {param}"}.get(kind, {"time_to_goal_s": "time"}.get(metric, "fuel"))


def _num(v, signed: bool) -> str:
    if v is None or v != v:
        return "-"
    return f"{v:+.3g}" if signed else f"{v:.3g}"
