"""``rattle6d run``, ``rattle6d compare`` and ``rattle6d view``."""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from rattle6d.exceptions import ScenarioError


def _nonnegative_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def add_run_parsers(sub) -> None:
    """Register ``run``, ``compare`` and ``view``."""
    p = sub.add_parser("run", help="run RATTLE end to end on a scenario")
    p.add_argument("scenario")
    p.add_argument("--seed", type=_nonnegative_int, default=0)
    p.add_argument("--nominal", action="store_true", help="gamma = 0 everywhere (baseline)")
    p.add_argument("--out", type=Path, default=None, help="output folder (runs/<name>-<seed>)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run_command)
    c = sub.add_parser("compare", help="info-aware vs nominal over several seeds")
    c.add_argument("scenario")
    c.add_argument("--seeds", type=_positive_int, default=5)
    c.add_argument("--first-seed", type=_nonnegative_int, default=0)
    c.add_argument("--jobs", type=_positive_int, default=2)
    c.add_argument("--out", type=Path, default=None)
    c.set_defaults(func=compare_command)
    v = sub.add_parser("view", help="serve a run's replay live in meshcat")
    v.add_argument("run_dir", type=Path)
    v.add_argument("--scenario", default=None, help="scenario file (default: from summary)")
    v.set_defaults(func=view_command)


class _ProgressBar:
    def __init__(self, total_s: float, stream=sys.stderr) -> None:
        self.total_s, self.stream, self._last = total_s, stream, -1.0

    def __call__(self, t_s: float, phase: str, estimate) -> None:
        if t_s - self._last < 1.0:
            return
        self._last = t_s
        frac = min(1.0, t_s / self.total_s)
        bar = "#" * int(30 * frac)
        est = " ".join(f"{k}={v[0]:.4g}" for k, v in estimate.as_dict().items())
        self.stream.write(f"\r[{bar:<30}] t={t_s:6.1f}s {phase:<5} {est}   ")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")


def run_command(args: argparse.Namespace) -> int:
    """Run, print a summary table, write the output folder; 0 when the goal is reached."""
    from rattle6d.loop import run
    from rattle6d.loop.result import default_out_dir
    from rattle6d.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    bar = None if args.quiet else _ProgressBar(scenario.run.time_limit_s)
    result = run(scenario, seed=args.seed, nominal=args.nominal, progress=bar)
    if bar is not None:
        bar.close()
    out = args.out or default_out_dir(scenario, args.seed, args.nominal)
    result.write(out)
    print_summary(result.summary)
    print(f"wrote {out}/ (summary.json, log.npz, estimates.png, trajectory.png, scene.html)")
    return 0 if result.reached_goal else 1


def print_summary(s: dict) -> None:
    """A short table of a run's summary."""
    rows = [
        ("status", s["status"]),
        ("time to goal [s]", _fmt(s["time_to_goal_s"])),
        ("fuel [N s]", _fmt(s["fuel_Ns"])),
        ("info-aware", s["info_aware"]),
        ("min clearance [m]", _fmt(s["min_clearance_m"])),
        (
            "real-time factor",
            f"{_fmt(s['real_time_factor'])} (loop), "
            f"{_fmt(s['real_time_factor_with_setup'])} (with "
            f"{_fmt(s['setup_s'])} s setup)",
        ),
        ("NMPC median / p95 [ms]", f"{_fmt(s['nmpc_ms']['median'])} / {_fmt(s['nmpc_ms']['p95'])}"),
        ("local plan median [ms]", _fmt(s["local_plan_ms"]["median"])),
        ("fallbacks", ", ".join(f"{k} {v}" for k, v in s["fallbacks"].items())),
    ]
    for name in s["theta_est"]:
        rows.append(
            (
                f"{name}  est / std / true",
                f"{_fmt(s['theta_est'][name])} / "
                f"{_fmt(s['theta_std'][name])} / {_fmt(s['theta_true'].get(name))}",
            )
        )
    width = max(len(r[0]) for r in rows)
    for k, v in rows:
        print(f"{k:<{width}}  {v}")


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _one_run(job: tuple[str, int, bool, str]) -> dict:
    from rattle6d.loop import run
    from rattle6d.scenario import load_scenario

    path, seed, nominal, out = job
    result = run(load_scenario(path), seed=seed, nominal=nominal)
    result.write(out, figures=False)
    return result.summary


def compare_command(args: argparse.Namespace) -> int:
    """K info-aware and K nominal runs in parallel processes, and the paper-style table."""
    from rattle6d.loop.outputs import write_json_atomic
    from rattle6d.scenario import load_scenario
    from rattle6d.viz import plot_comparison

    scenario = load_scenario(args.scenario)
    out = args.out or Path("runs") / f"{scenario.name}-compare"
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    jobs = [
        (str(args.scenario), s, nominal, str(out / f"{'nominal' if nominal else 'info'}-{s}"))
        for s in seeds
        for nominal in (False, True)
    ]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        summaries = list(pool.map(_one_run, jobs))
    info = [s for s, j in zip(summaries, jobs, strict=True) if not j[2]]
    nominal = [s for s, j in zip(summaries, jobs, strict=True) if j[2]]
    table = comparison_table(info, nominal)
    write_json_atomic(
        out / "compare.json",
        {
            "scenario": scenario.name,
            "seeds": list(seeds),
            "table": table,
            "info_aware": info,
            "nominal": nominal,
        },
    )
    plot_comparison(info, nominal, out / "compare.png")
    print_comparison(table)
    print(f"wrote {out}/compare.json, compare.png")
    return 0


def comparison_table(info: list[dict], nominal: list[dict]) -> dict:
    """% change of info-aware vs nominal (paper Table "hardware"): variance, error, time, fuel."""
    names = list(info[0]["theta_std"]) if info else []

    def mean(rows, fn):
        vals = [fn(r) for r in rows]
        vals = [v for v in vals if v is not None and np.isfinite(v)]
        return float(np.mean(vals)) if vals else float("nan")

    def pct(a, b):
        return 100.0 * (a - b) / b if b and np.isfinite(a) and np.isfinite(b) else float("nan")

    table: dict = {"parameters": {}}
    for n in names:
        var_i = mean(info, lambda r, n=n: r["theta_std"][n] ** 2)
        var_n = mean(nominal, lambda r, n=n: r["theta_std"][n] ** 2)
        err_i = mean(info, lambda r, n=n: abs(r["theta_est"][n] - r["theta_true"][n]))
        err_n = mean(nominal, lambda r, n=n: abs(r["theta_est"][n] - r["theta_true"][n]))
        table["parameters"][n] = {
            "variance_change_pct": pct(var_i, var_n),
            "error_info": err_i,
            "error_nominal": err_n,
            "error_change_pct": pct(err_i, err_n),
        }
    for key in ("time_to_goal_s", "fuel_Ns"):
        a, b = mean(info, lambda r, k=key: r[k]), mean(nominal, lambda r, k=key: r[k])
        table[key] = {"info": a, "nominal": b, "change_pct": pct(a, b)}
    table["reached"] = {
        "info": sum(r["reached_goal"] for r in info),
        "nominal": sum(r["reached_goal"] for r in nominal),
        "runs": len(info),
    }
    return table


def print_comparison(table: dict) -> None:
    """Print the comparison table."""
    print(f"{'parameter':<10} {'var change %':>13} {'err info':>11} {'err nominal':>12}")
    for n, row in table["parameters"].items():
        print(
            f"{n:<10} {row['variance_change_pct']:>13.1f} {row['error_info']:>11.4g} "
            f"{row['error_nominal']:>12.4g}"
        )
    for key in ("time_to_goal_s", "fuel_Ns"):
        r = table[key]
        print(
            f"{key:<14} info {r['info']:.4g}  nominal {r['nominal']:.4g}  "
            f"change {r['change_pct']:+.1f} %"
        )
    r = table["reached"]
    print(f"goal reached: info {r['info']}/{r['runs']}, nominal {r['nominal']}/{r['runs']}")


def view_command(args: argparse.Namespace) -> int:
    """Serve a run folder's replay on localhost until Ctrl-C."""
    from rattle6d.model.robot import load_robot
    from rattle6d.scenario import load_scenario
    from rattle6d.viz import serve_forever, serve_replay

    summary_path = args.run_dir / "summary.json"
    if not (args.run_dir / "log.npz").is_file():
        raise ScenarioError(
            f"{args.run_dir}: no log.npz here; give a folder written by 'rattle6d run'"
        )
    scenario_path = args.scenario
    if scenario_path is None:
        summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
        scenario_path = summary.get("scenario_file") or Path("scenarios") / (
            f"{summary.get('scenario', '')}.toml"
        )
    scenario = load_scenario(scenario_path)
    server = serve_replay(args.run_dir, scenario, load_robot(scenario.robot))
    print("Ctrl-C to stop")
    serve_forever(server)
    return 0
