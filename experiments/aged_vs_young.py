"""The aged-versus-young study: a young model against its aged re-adaptations at 1.0 and 1.3 m/s.

    python experiments/aged_vs_young.py [--duration 60] [--out runs/aged_vs_young] [--short]
                                        [--fitness gait|force|metabolic] [--set RUN=PARAMS ...]

The trio (``--fitness``): ``gait`` (default) is the predictive gait's representative seed pair
(young ``experiments/params/young-1.3-seed3.toml``, ``aged-1.0``, ``aged-1.3``: the predictive
objective, nine muscles, re-adapted under the aged condition; experiments/aged_seeds.md);
``force`` is the thesis' (chapter 4: ``young-1.3-thesis``, ``aged-1.0-thesis``,
``aged-1.3-thesis``, the thesis' speed + muscle-force fitness); ``metabolic`` the thesis' trio
re-adapted with the Umberger effort (experiments/aged_fitness.md).

Simulates the three models with ``geyer-gait simulate`` (500 Hz recording) into OUT/<name>/,
runs ``geyer-gait analyze`` on each and ``geyer-gait compare young aged-X --json`` for both aged
models, then prints and writes (markdown and CSV) the spatio-temporal table (thesis Table 4.1)
and the 23-trend table with the confirmed counts. ``--short`` walks 10 s without figures (CI).
``experiments/aged_vs_young.ipynb`` imports ``run_study`` from here.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import runner  # noqa: E402

REPO = runner.REPO

#: the representative seed's young model: the young side of the shipped aged-1.0 / aged-1.3
#: (the medoid seed of experiments/aged_seeds.py)
GAIT_YOUNG = "experiments/params/young-1.3-seed3.toml"
# (run name, parameter set, conditions): the thesis' trio, the runs every variant swaps into
MODELS = [("young", "young-1.3-thesis", []),
          ("aged-1.0", "aged-1.0-thesis", ["aged"]),
          ("aged-1.3", "aged-1.3-thesis", ["aged"])]
AGED = ("aged-1.0", "aged-1.3")
#: fitness variant -> the parameter sets it swaps in: "gait" the predictive objective's
#: representative seed pair (experiments/aged_seeds.md), "force" the thesis' fitness (speed,
#: survival, muscle-force effort; the sets of experiments/aged_sets.md), "metabolic" the same
#: with the Umberger 2003 metabolic effort for all three models (experiments/aged_fitness.md)
VARIANTS = {"gait": {"young": str(REPO / GAIT_YOUNG), "aged-1.0": "aged-1.0",
                     "aged-1.3": "aged-1.3"},
            "force": {},
            "metabolic": {"young": "young-1.3-metabolic", "aged-1.0": "aged-1.0-metabolic",
                          "aged-1.3": "aged-1.3-metabolic"}}
DEFAULT_VARIANT = "gait"
#: the self-selected speed pair (issue 18 item 3): run name -> (parameter file, conditions)
SELF_SELECTED = {"self-selected-young": ("experiments/params/young-self-selected.toml", []),
                 "self-selected-aged": ("experiments/params/aged-self-selected.toml", ["aged"])}
#: the robust scoring over the three seed pairs as committed (aged_seeds.py, 60-s walks)
SEEDS_RESULT = "experiments/aged_seeds.json"
#: variant -> how its aged sets were re-adapted (``geyer-gait optimize`` flags: objective,
#: effort, space, sampler), for the examples that re-adapt them again (exo_aged.py)
ADAPTATION = {"gait": {"objective": "gait", "effort": None, "space": "local-rf-bfsh",
                       "sampler": "cmaes"},
              "force": {"objective": None, "effort": "force", "space": "table1", "sampler": "tpe"},
              "metabolic": {"objective": None, "effort": "umberger", "space": "table1",
                            "sampler": "tpe"}}


def trio(variant: str = DEFAULT_VARIANT) -> dict[str, str]:
    """Run name (young, aged-1.0, aged-1.3) -> parameter set of the ``variant``'s trio."""
    if variant not in VARIANTS:
        raise ValueError(f"trio = {variant!r} is not one of: {', '.join(VARIANTS)}")
    return {n: p for n, p, _ in models(VARIANTS[variant])}
SHORT_DURATION = 10.0  # s: 8 s leaves too few strides after the first 3 for a mean cycle
RECORD_HZ = 500

# thesis Table 4.1 (its "step frequency" and "step length" are per stride: 0.92 strides/s)
THESIS_TABLE_4_1 = {"young": {"speed_m_s": 1.3, "stride_frequency_hz": 0.92,
                              "stride_length_m": 1.42},
                    "aged-1.0": {"speed_m_s": 1.0, "stride_frequency_hz": 0.77,
                                 "stride_length_m": 1.30},
                    "aged-1.3": {"speed_m_s": 1.3, "stride_frequency_hz": 0.89,
                                 "stride_length_m": 1.46}}

# (key in metrics.json, or else in summary.json, label, format)
SPATIOTEMPORAL = [("speed_m_s", "speed [m/s]", ".3f"),
                  ("cadence_steps_per_min", "cadence [steps/min]", ".1f"),
                  ("stride_time_s", "stride time [s]", ".3f"),
                  ("step_length_m", "step length [m]", ".3f"),
                  ("stride_length_m", "stride length [m]", ".3f"),
                  ("stance_pct", "stance [% cycle]", ".1f"),
                  ("swing_pct", "swing [% cycle]", ".1f"),
                  ("double_support_pct", "double support [% cycle]", ".1f"),
                  ("trunk_lean_mean_deg", "trunk forward lean, mean [deg]", ".1f"),
                  ("cost_of_transport_umberger_J_per_kg_m",
                   "metabolic cost of transport, Umberger 2003 [J/(kg m)]", ".2f"),
                  ("n_cycles", "cycles analysed", "d")]

BAR = 18  # the bar: confirmed trends out of 23 for each aged model


def models(sets: dict[str, str] | None = None, aged_conditions: list[str] | None = None
           ) -> list[tuple[str, str, list[str]]]:
    """MODELS with the parameter sets of ``sets`` (run name -> set name or TOML file) swapped in
    and ``aged_conditions`` added to the aged models' conditions."""
    sets = sets or {}
    unknown = set(sets) - {n for n, _, _ in MODELS}
    if unknown:
        raise ValueError(f"--set: unknown run {sorted(unknown)[0]!r}; allowed: "
                         + ", ".join(n for n, _, _ in MODELS))
    extra = list(aged_conditions or [])
    return [(n, sets.get(n, p), c + extra if n in AGED else c) for n, p, c in MODELS]


def simulate_cmd(name: str, params: str, conditions: list[str], duration: float) -> list[str]:
    return runner.simulate_cmd(name, params, conditions, duration, record_hz=RECORD_HZ)


def commands(duration: float, figures: bool = True, sets: dict[str, str] | None = None,
             aged_conditions: list[str] | None = None) -> list[str]:
    """The study as shell commands, run inside OUT."""
    nf = [] if figures else ["--no-figures"]
    out = [" ".join(simulate_cmd(n, p, c, duration))
           for n, p, c in models(sets, aged_conditions)]
    out += [" ".join(["geyer-gait", "analyze", n, *nf]) for n, _, _ in MODELS]
    out += [" ".join(["geyer-gait", "compare", "young", n, "--json", *nf]) for n in AGED]
    return out


def _reusable(run_dir: Path, duration: float, params: str, conditions: list[str]) -> bool:
    """A run already in OUT of the same parameter set and conditions that walked the same
    duration."""
    try:
        s = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return False
    same_set = params in (s.get("params_name"), s.get("params_source")) or (
        Path(params).is_file() and Path(params).resolve() == Path(s.get("params_source", "")))
    from geyer_env import conditions as cn

    same_conditions = ([c.get("name") for c in s.get("conditions", [])]
                       == list(cn.resolve(conditions).names))
    return ((run_dir / "timeseries.csv").is_file() and not s.get("fell") and same_set
            and runner.walked_same_set(s, params) and same_conditions
            and abs(s.get("time_alive_s", -1.0) - duration) < 0.01)


def walk(out: Path, name: str, params: str, conditions: list[str], duration: float,
         reuse: bool, figures: bool, verbose: bool = False) -> tuple[dict, dict | None]:
    """Simulate ``params`` into OUT/``name`` (kept with ``reuse`` when :func:`_reusable`) and
    analyse it unless it fell: its summary.json and metrics.json (None after a fall)."""
    run_dir = out / name
    if not (reuse and _reusable(run_dir, duration, params, conditions)):
        line = runner.run(simulate_cmd(name, params, conditions, duration), out)
        if verbose:
            print(line.strip().splitlines()[-1] if line.strip() else name)
    summary = json.loads((run_dir / "summary.json").read_text())
    if summary.get("fell"):
        return summary, None
    runner.run(["geyer-gait", "analyze", name, *([] if figures else ["--no-figures"])], out)
    return summary, json.loads((run_dir / "metrics.json").read_text())


def run_study(duration: float = 60.0, out: str | Path = "runs/aged_vs_young",
              short: bool = False, reuse: bool = False, verbose: bool = True,
              sets: dict[str, str] | None = None, fitness: str = DEFAULT_VARIANT,
              aged_conditions: list[str] | None = None) -> dict:
    """Simulate, analyse and compare; writes the tables into ``out``; returns the results.

    ``fitness`` picks the trio of parameter sets (VARIANTS); ``sets`` swaps other parameter
    sets in on top (e.g. ``{"aged-1.3": "my-aged.toml"}``)."""
    if fitness not in VARIANTS:
        raise ValueError(f"fitness = {fitness!r} is not one of: {', '.join(VARIANTS)}")
    if sets and set(sets) >= {n for n, _, _ in MODELS}:  # all three swapped: no variant left
        label = "--set " + ", ".join(f"{n}={sets[n]}" for n, _, _ in MODELS)
    else:
        label = fitness + (f", with --set {', '.join(sorted(sets))}" if sets else "")
    sets_swapped = bool(sets)
    sets = {**VARIANTS[fitness], **(sets or {})}
    if short:
        duration = min(duration, SHORT_DURATION)
    figures = not short
    nf = [] if figures else ["--no-figures"]
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    summaries, metrics = {}, {}
    for name, params, conds in models(sets, aged_conditions):
        summaries[name], metrics[name] = walk(out, name, params, conds, duration, reuse,
                                              figures, verbose)
        if summaries[name].get("fell"):
            raise RuntimeError(f"{name} fell at {summaries[name].get('time_alive_s')} s")
    compares = {}
    for name in AGED:
        text = runner.run(["geyer-gait", "compare", "young", name, "--json", *nf], out)
        compares[name] = json.loads(text)
    res = {"duration_s": duration, "short": short, "out": str(out), "fitness": fitness,
           "variant": label,
           "sets": {n: p for n, p, _ in models(sets)},
           "conditions": {n: c for n, _, c in models(sets, aged_conditions)},
           "commands": commands(duration, figures, sets, aged_conditions),
           "spatiotemporal": {n: {k: {**summaries[n], **metrics[n]}.get(k)
                                  for k, _, _ in SPATIOTEMPORAL} for n, _, _ in MODELS},
           "thesis_table_4_1": THESIS_TABLE_4_1,
           "trends": trend_rows(compares),
           "confirmed": {n: compares[n]["confirmed"] for n in AGED},
           "total": {n: compares[n]["total"] for n in AGED},
           "bar": BAR,
           "trend_source": compares[AGED[0]]["trend_source"]}
    res["figures"] = {
        "analyze": {n: sorted(str(p.relative_to(out)) for p in (out / n / "figures").glob("*.png"))
                    for n, _, _ in MODELS},
        "compare": {n: sorted(str(p.relative_to(out))
                              for p in (out / n / "compare_young").glob("*.png")) for n in AGED}}
    if fitness == DEFAULT_VARIANT and not sets_swapped:
        res["self_selected"] = self_selected_speed(out, duration, reuse, figures)
        res["robust"] = robust_counts(out, duration, short, reuse)
    write_tables(res, out)
    if verbose:
        print(spatiotemporal_markdown(res))
        print()
        print(trends_markdown(res))
        for extra in (robust_markdown(res), self_selected_markdown(res)):
            if extra:
                print()
                print(extra)
    return res


def self_selected_speed(out: Path, duration: float, reuse: bool = False,
                        figures: bool = False) -> dict:
    """Walk the young and aged self-selected sets (no target speed in their objective) and
    report each one's speed, cadence and step length and whether the aged one walks slower:
    a prediction, since neither optimisation was given a speed."""
    rows = {}
    for name, (params, conds) in SELF_SELECTED.items():
        path = REPO / params
        if not path.is_file():
            return {"error": f"{params} is not shipped yet"}
        s, m = walk(out, name, str(path), conds, duration, reuse, figures)
        row = {"params": params, "conditions": conds, "fell": bool(s.get("fell")),
               "time_alive_s": s.get("time_alive_s")}
        if m is not None:
            row.update({k: m.get(k) for k in ("speed_m_s", "cadence_steps_per_min",
                                              "step_length_m", "double_support_pct")})
            row["cost_of_transport_umberger_J_per_kg_m"] = s.get(
                "cost_of_transport_umberger_J_per_kg_m")
        rows[name] = row
    y, a = rows["self-selected-young"], rows["self-selected-aged"]
    walked = not (y["fell"] or a["fell"])
    return {"runs": rows, "aged_slower": (a["speed_m_s"] < y["speed_m_s"]) if walked else None,
            "speed_ratio": (a["speed_m_s"] / y["speed_m_s"]) if walked else None}


def robust_counts(out: Path, duration: float, short: bool, reuse: bool) -> dict:
    """The trends over the three seed pairs (aged_seeds.py): re-walked into OUT/seeds for a
    full-length study (runs already there are reused with ``reuse``), read from the committed
    SEEDS_RESULT in short mode (ten seconds of nine walks would score noise)."""
    import aged_seeds

    if short:
        res = json.loads((REPO / SEEDS_RESULT).read_text())
        source = f"{SEEDS_RESULT} (committed, {res['duration_s']:g}-s walks)"
    else:
        res = aged_seeds.run([1, 2, 3], ["1.3", "1.0"], duration, out / "seeds", reuse, False)
        source = f"{out / 'seeds'} ({duration:g}-s walks)"
    keys = ("confirmed_in_every_pair", "contradicted_in_every_pair", "single_run_confirmed",
            "total", "target_confirmed_in_every_pair")
    return {"source": source, "representative": res.get("representative"),
            "per_speed": {v: {**{k: sc.get(k) for k in keys},
                              "per_pair": [p["confirmed"] for p in sc.get("pairs", [])],
                              "trends": sc.get("trends", [])}
                          for v, sc in res["trends"].items()}}


def trend_rows(compares: dict) -> list[dict]:
    """One row per metric: expected direction, its source, young, each aged value, confirmed."""
    first = compares[AGED[0]]["trends"]
    rows = []
    for i, t in enumerate(first):
        row = {"metric": t["metric"], "unit": t["unit"], "expected": t["expected"],
               "wording": t["expected_wording"],
               "source": "literature" if "literature" in t["direction_source"] else "thesis",
               "doubtful": t["doubtful"], "young": t["a"]}
        for n in AGED:
            tn = compares[n]["trends"][i]
            assert tn["metric"] == t["metric"]
            row[n] = tn["b"]
            row[f"{n}_confirmed"] = tn["confirmed"]
        rows.append(row)
    return rows


def _fmt(x, f: str) -> str:
    if x is None:
        return "–"
    return format(x, f)


def spatiotemporal_markdown(res: dict) -> str:
    names = [n for n, _, _ in MODELS]
    lines = ["| quantity | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    st = res["spatiotemporal"]
    for k, label, f in SPATIOTEMPORAL:
        lines.append(f"| {label} | " + " | ".join(_fmt(st[n][k], f) for n in names) + " |")
    th = res["thesis_table_4_1"]
    lines.append("| thesis Table 4.1: speed [m/s] | "
                 + " | ".join(f"{th[n]['speed_m_s']:.1f}" for n in names) + " |")
    lines.append("| thesis: stride frequency [1/s] (cadence [steps/min]) | "
                 + " | ".join(f"{th[n]['stride_frequency_hz']:.2f} "
                              f"({th[n]['stride_frequency_hz'] * 120:.0f})" for n in names) + " |")
    lines.append("| thesis: stride length [m] | "
                 + " | ".join(f"{th[n]['stride_length_m']:.2f}" for n in names) + " |")
    return "\n".join(lines)


def trends_markdown(res: dict) -> str:
    lines = ["| metric | expected (aged vs young) | source | young | aged-1.0 | ok | aged-1.3 "
             "| ok |", "|---|---|---|---|---|---|---|---|"]
    for r in res["trends"]:
        src = r["source"] + (", doubtful" if r["doubtful"] else "")
        lines.append(f"| {r['metric']} [{r['unit']}] | {r['expected']} | {src} | "
                     f"{r['young']:.3f} | {r['aged-1.0']:.3f} | "
                     f"{'yes' if r['aged-1.0_confirmed'] else 'no'} | {r['aged-1.3']:.3f} | "
                     f"{'yes' if r['aged-1.3_confirmed'] else 'no'} |")
    c, t = res["confirmed"], res["total"]
    lines.append("")
    lines.append(f"Confirmed: aged-1.0 {c['aged-1.0']}/{t['aged-1.0']}, aged-1.3 "
                 f"{c['aged-1.3']}/{t['aged-1.3']} (bar: >= {res['bar']}/23; thesis 14/23 and "
                 f"12/23, re-analysis of its code 7/23 and 5/23); sets: {res['variant']}.")
    return "\n".join(lines)


def robust_markdown(res: dict) -> str:
    """The headline counts over the three seed pairs, beside the single pair's."""
    rob = res.get("robust")
    if not rob:
        return ""
    lines = ["| aged speed | confirmed in every pair | contradicted in every pair | per pair "
             "| first pair alone | target |", "|---|---|---|---|---|---|"]
    for v, r in rob["per_speed"].items():
        lines.append(f"| {v} m/s | **{r['confirmed_in_every_pair']}**/{r['total']} | "
                     f"{r['contradicted_in_every_pair']} | "
                     + ", ".join(str(c) for c in r["per_pair"])
                     + f" | {r['single_run_confirmed']} | "
                     f"≥ {r['target_confirmed_in_every_pair']} |")
    rep = rob.get("representative") or {}
    lines += ["", f"Three seed pairs, from {rob['source']}"
              + (f"; representative (medoid) seed {rep['seed']}." if "seed" in rep else ".")]
    return "\n".join(lines)


def self_selected_markdown(res: dict) -> str:
    ss = res.get("self_selected")
    if not ss:
        return ""
    if "error" in ss:
        return f"Self-selected speed: {ss['error']}."
    lines = ["| self-selected | speed [m/s] | cadence [steps/min] | step length [m] |",
             "|---|---|---|---|"]
    for n, r in ss["runs"].items():
        if r["fell"]:
            lines.append(f"| {n} | fell at {r['time_alive_s']:.1f} s | – | – |")
        else:
            lines.append(f"| {n} | {r['speed_m_s']:.3f} | {r['cadence_steps_per_min']:.1f} | "
                         f"{r['step_length_m']:.3f} |")
    if ss["aged_slower"] is not None:
        lines += ["", f"The aged model chooses a {'slower' if ss['aged_slower'] else 'faster'} "
                  f"speed than the young one ({ss['speed_ratio']:.2f} times; older adults: "
                  "slower)."]
    return "\n".join(lines)


def write_tables(res: dict, out: Path) -> None:
    names = [n for n, _, _ in MODELS]
    with (out / "spatiotemporal.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["quantity", *names])
        for k, _, _ in SPATIOTEMPORAL:
            w.writerow([k, *(res["spatiotemporal"][n][k] for n in names)])
    with (out / "trends.csv").open("w", newline="") as f:
        w = csv.writer(f)
        keys = ["metric", "unit", "expected", "source", "doubtful", "wording", "young",
                "aged-1.0", "aged-1.0_confirmed", "aged-1.3", "aged-1.3_confirmed"]
        w.writerow(keys)
        for r in res["trends"]:
            w.writerow([r[k] for k in keys])
    (out / "spatiotemporal.md").write_text(spatiotemporal_markdown(res) + "\n")
    (out / "trends.md").write_text(trends_markdown(res) + "\n")
    for name, text in (("robust.md", robust_markdown(res)),
                       ("self_selected.md", self_selected_markdown(res))):
        if text:
            (out / name).write_text(text + "\n")
    (out / "study.json").write_text(json.dumps(res, indent=2) + "\n")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=60.0, help="walk duration [s] (default 60)")
    p.add_argument("--fitness", choices=tuple(VARIANTS), default=DEFAULT_VARIANT,
                   help="which trio: the predictive gait's representative seed pair (gait, "
                        "default), the thesis' force fitness (force) or its metabolic variant")
    p.add_argument("--out", default=None,
                   help="output folder (default runs/aged_vs_young, -force or -metabolic "
                        "appended for those trios)")
    p.add_argument("--short", action="store_true",
                   help=f"{SHORT_DURATION:g} s walks, no figures (CI)")
    p.add_argument("--reuse", action="store_true",
                   help="keep runs already in OUT that walked the same duration")
    p.add_argument("--set", action="append", default=[], metavar="RUN=PARAMS",
                   help="simulate RUN (young, aged-1.0, aged-1.3) with another parameter set "
                        "(name or TOML file); repeatable")
    a = p.parse_args(argv)
    if a.duration <= 0:
        p.error("--duration must be > 0")
    sets = {}
    for item in a.set:
        name, sep, params = item.partition("=")
        if not sep or not params:
            p.error(f"--set {item!r}: expected RUN=PARAMS")
        sets[name] = str(Path(params).resolve()) if Path(params).is_file() else params
    try:
        models(sets)
    except ValueError as e:
        p.error(str(e))
    out = a.out or "runs/aged_vs_young" + ("" if a.fitness == DEFAULT_VARIANT
                                           else f"-{a.fitness}")
    run_study(a.duration, out, short=a.short, reuse=a.reuse, sets=sets, fitness=a.fitness)
    return 0


if __name__ == "__main__":
    sys.exit(main())
