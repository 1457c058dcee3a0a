"""README tables of the information study (from ``tools/results/study_information.json``)."""

from __future__ import annotations

import math

from study_tables import fmt_change, fmt_value

BEGIN, END = "<!-- study:begin -->", "<!-- study:end -->"
#: Goals the study is judged against (changes in %, against the nominal planner).
GOALS = {"Izz": -60.0, "weighted_trace": -50.0, "time": 10.0, "fuel": 20.0, "ttp": -50.0}


def readme_block(text: str) -> str:
    return text.split(BEGIN, 1)[1].split(END, 1)[0].strip()


def replace_block(text: str, block: str) -> str:
    head, rest = text.split(BEGIN, 1)
    return head + BEGIN + "\n" + block + "\n" + END + rest.split(END, 1)[1]


def _c(cell: dict, metric: str) -> float:
    v = cell["metrics"][metric].get("change_pct", math.nan)
    return math.nan if v is None else v


def _mm(noise: float) -> str:
    return f"{1000 * noise:g}"


def _envelope(g: dict) -> list[str]:
    cells = [c for c in g["cells"] if c["kind"] == "exponential" and c["gamma0"]]
    lines = [
        "| payload | noise [mm/s] | gamma0 | var m | var cx | var cy | var Izz | weighted trace"
        " | mean error | time to goal | fuel | time to precision | NEES (band) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in cells:
        m = c["metrics"]
        lo, hi = c["nees_band"]
        lines.append(
            f"| {c['scenario']} | {_mm(c['noise_mps'])} | {c['gamma0']:g} | "
            + " | ".join(fmt_change(m[f"variance/{p}"]) for p in ("m", "cx", "cy", "Izz"))
            + f" | {fmt_change(m['weighted_trace'])} | {fmt_change(m['relative_error'])}"
            f" | {fmt_change(m['time_to_goal_s'])} | {fmt_change(m['fuel_Ns'])}"
            f" | {fmt_change(m['time_to_precision_s'])}"
            f" | {c['nees_mean']:.2f} ({lo:.2f}-{hi:.2f}){'' if c['nees_in_band'] else ' out'} |"
        )
    return lines


def _precision_rows(g: dict) -> list[str]:
    """Schedules and the identify-first baseline at the scenarios' own noise (5 mm/s)."""
    lines = [
        "| payload | planner | time to precision, median [s] | fuel to precision, median"
        " [N s] | time to goal [s] | fuel [N s] | weighted trace | reached precision |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in g["cells"]:
        if c["noise_mps"] != 0.005 or (
            c["kind"] == "exponential" and c["gamma0"] not in (0, 15, 50)
        ):
            continue
        if c["kind"] == "excitation":
            name = f"excite {c['excitation_s']:g} s, then nominal"
        elif not c["gamma0"]:
            name = "nominal (gamma0 = 0)"
        else:
            name = f"RATTLE, {c['kind']} schedule, gamma0 {c['gamma0']:g}"
        m = c["metrics"]

        def both(key, digits=3, m=m):
            e = m[key]
            ch = fmt_change(e)
            return fmt_value(e, digits) + ("" if ch == "-" else f" ({ch})")

        lines.append(
            f"| {c['scenario']} | {name} | {both('time_to_precision_s')} | "
            f"{both('fuel_to_precision_Ns')} | {both('time_to_goal_s')} | {both('fuel_Ns')} | "
            f"{both('weighted_trace')} | {c['reached_precision']}/{c['ok']} |"
        )
    return lines


def _iss(iss: dict) -> list[str]:
    params = iss["scenarios"][0]["params"]
    lines = [
        "| route | "
        + " | ".join(f"var {p}" for p in params)
        + " | weighted trace | time to goal | fuel | time to precision |",
        "|---|" + "---|" * (len(params) + 4),
    ]
    for s in iss["scenarios"]:
        m = s["metrics"]
        lines.append(
            f"| {s['scenario']} | "
            + " | ".join(fmt_change(m[f"variance/{p}"]) for p in params)
            + f" | {fmt_change(m['weighted_trace'])} | {fmt_change(m['time_to_goal_s'])}"
            f" | {fmt_change(m['fuel_Ns'])} | {fmt_change(m['time_to_precision_s'])} |"
        )
    lines += [
        "",
        "| route | runs reached (info / nominal) | mean final NEES over all runs (95 % band)"
        " | runs with every final abs(z) <= 3 | measurements gated out |",
        "|---|---|---|---|---|",
    ]
    for s in iss["scenarios"]:
        p = s["pooled"]
        lo, hi = p["nees_band"]
        lines.append(
            f"| {s['scenario']} | {s['info']['reached']}/{s['info']['runs']} / "
            f"{s['nominal']['reached']}/{s['nominal']['runs']} | {p['nees_mean']:.1f} "
            f"({lo:.1f}-{hi:.1f}){'' if p['nees_in_band'] else ', out'} | "
            f"{100 * p['all_z_within_3']:.0f} % | {100 * p['gated_share']:.2f} % |"
        )
    return lines


def goals(data: dict) -> list[str]:
    g = [c for c in data["granite"]["cells"] if c["kind"] == "exponential" and c["gamma0"]]
    met = [
        c
        for c in g
        if _c(c, "variance/Izz") <= GOALS["Izz"]
        and _c(c, "weighted_trace") <= GOALS["weighted_trace"]
        and _c(c, "time_to_goal_s") <= GOALS["time"]
        and _c(c, "fuel_Ns") <= GOALS["fuel"]
    ]
    ttp = [c for c in data["granite"]["cells"] if _c(c, "time_to_precision_s") <= GOALS["ttp"]]
    band = [c for c in data["granite"]["cells"] if c["nees_in_band"]]
    iss_band = [s for s in data["iss"]["scenarios"] if s["pooled"]["nees_in_band"]]

    def names(cells):
        return (
            "; ".join(
                f"{c['scenario']} {_mm(c['noise_mps'])} mm/s gamma0 {c['gamma0']:g}" for c in cells
            )
            or "none"
        )

    return [
        f"* Izz variance <= {GOALS['Izz']:+.0f} % and weighted trace <= "
        f"{GOALS['weighted_trace']:+.0f} % at <= {GOALS['time']:+.0f} % time and <= "
        f"{GOALS['fuel']:+.0f} % fuel: {len(met)} of {len(g)} cells ({names(met)}).",
        f"* Time to precision <= {GOALS['ttp']:+.0f} % against nominal: {len(ttp)} cells "
        f"({names(ttp)}).",
        f"* Mean NEES inside its 95 % band: {len(band)} of {len(data['granite']['cells'])} "
        f"granite cells, {len(iss_band)} of {len(data['iss']['scenarios'])} ISS routes.",
    ]


def render(data: dict) -> str:
    g = data["granite"]
    n = len(g["seeds"])
    return "\n".join(
        [
            f"`python tools/study_information.py run && python tools/study_information.py report`"
            f" ({n} seeds per cell on the table, {len(data['iss']['seeds'])} per ISS route and "
            "mode; changes against the nominal planner on the same seeds, mean with a paired "
            "bootstrap 95 % interval; time and fuel to precision: medians, a run that never "
            "gets there counts as infinite).",
            "",
            "**Envelope (3-DOF, exponential schedule).** Change of the final variance, of the "
            "weighted trace of the final covariance (the planner's weights over the prior "
            "variance), of the mean error (over the parameters, in units of their precision "
            "scale), of time and fuel, against gamma0 = 0 at the same noise:",
            "",
            *_envelope(g),
            "",
            "**Reaching a precision** (every parameter's std below 1 % of its scale and staying"
            " there), at 5 mm/s: the paper's schedule, the covariance-driven one and an "
            "identification manoeuvre before a nominal transfer (changes against nominal):",
            "",
            *_precision_rows(g),
            "",
            "**6-DOF ISS, all 10 parameters**, info-aware against nominal:",
            "",
            *_iss(data["iss"]),
            "",
            "Against the goals:",
            "",
            *goals(data),
        ]
    )
