"""Which of the re-adaptation's reflex changes cause which trends? Walk every aged model with
some of its reflex parameters put back to its young model's values (not re-optimised) and score
it against the study's young walk.

    python experiments/restore_reflexes.py STUDY [STUDY ...] --names G_TA l_off_TA G_SOLTA
                                           [--duration 60] [--out runs/restore_reflexes]
                                           [--label NAME ...] [--json FILE]

Each STUDY is a folder that ``aged_vs_young.py`` (or ``aged_fitness.py``) wrote: its
``study.json`` names the three parameter sets, its ``young`` folder holds the analysed young walk.
For study k and aged model A the script writes OUT/k-A/params.toml (A's set with ``--names``
taken from the young set), walks it ``--duration`` s under A's conditions of the study
(``simulate``), analyses it and compares it with STUDY/young (``analyze``, ``compare``). A
counterfactual, not a re-adaptation: a restored model may fall or miss its target speed (±0.05
m/s, the criterion of a valid aged model), and only those on target are counted. Writes the
markdown summary (``--out``/summary.md and stdout): per aged model how many fall, how many
walk on target, their mean count before and after, and per trend how many of those on target
confirm it before and after.
"""

from __future__ import annotations

import argparse
import json
import shlex
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from aged_fitness import off_target  # noqa: E402
from runner import read_json, run, simulate_cmd  # noqa: E402
from trend_consensus import AGED, load  # noqa: E402


def aged_conditions(study: dict, model: str) -> list[str]:
    """The conditions the study walked ``model`` under: its ``conditions`` table, or (studies
    written before it existed) the ``--condition`` arguments of its simulate command."""
    if "conditions" in study:
        return list(study["conditions"][model])
    for c in study.get("commands", []):
        words = shlex.split(c)
        if words[:2] == ["geyer-gait", "simulate"] and words[words.index("--out") + 1] == model:
            return [words[i + 1] for i, w in enumerate(words) if w == "--condition"]
    raise SystemExit(f"restore_reflexes: {study['_dir']}: no conditions recorded for {model}")


def restore(study: dict, k: int, names: list[str], duration: float, out: Path) -> dict:
    """Walk and score the study's aged models with ``names`` from the young set."""
    from geyer_env.controllers import params as pr

    sets = {n: pr.load(study["sets"][n]) for n in ("young", *AGED)}
    young_dir = Path(study["_dir"]).resolve() / "young"
    verdicts = {t["metric"]: t for t in study["trends"]}
    res = {}
    for a in AGED:
        run_dir = out / f"{k}-{a}"
        run_dir.mkdir(parents=True, exist_ok=True)
        restored = sets[a].with_values(**{n: sets["young"].reflex[n] for n in names})
        params = run_dir / "params.toml"
        params.write_text(restored.to_toml(
            f"{a} of {study['_dir']} with {', '.join(names)} of its young set"))
        run(simulate_cmd(str(run_dir / "walk"), str(params), aged_conditions(study, a),
                         duration), out)
        summary = read_json(run_dir / "walk" / "summary.json")
        r = {"study": study["_dir"], "fell": summary["fell"],
             "time_alive_s": summary["time_alive_s"], "speed_m_s": summary["mean_speed_m_s"],
             "before": {m: bool(t[f"{a}_confirmed"]) for m, t in verdicts.items()}}
        r["on_target"] = not r["fell"] and not off_target({a: r["speed_m_s"]})
        if not r["fell"]:
            run(["geyer-gait", "analyze", str(run_dir / "walk"), "--no-figures"], out)
            cmp = json.loads(run(["geyer-gait", "compare", str(young_dir), str(run_dir / "walk"),
                                  "--json", "--no-figures"], out))
            r["after"] = {t["metric"]: bool(t["confirmed"]) for t in cmp["trends"]}
            r["after_values"] = {t["metric"]: t["b"] for t in cmp["trends"]}
        res[a] = r
    return res


def summarise(results: list[dict]) -> dict:
    """Per aged model: falls, models on target, mean counts and per-trend confirmations of
    those on target, before and after the restore."""
    out = {}
    for a in AGED:
        rs = [r[a] for r in results]
        ok = [r for r in rs if r["on_target"]]
        metrics = list(rs[0]["before"])
        out[a] = {"n": len(rs), "fell": sum(r["fell"] for r in rs), "on_target": len(ok),
                  "mean_before": statistics.fmean(sum(r["before"].values()) for r in ok)
                  if ok else None,
                  "mean_after": statistics.fmean(sum(r["after"].values()) for r in ok)
                  if ok else None,
                  "trends": {m: (sum(r["before"][m] for r in ok), sum(r["after"][m] for r in ok))
                             for m in metrics}}
    return out


def markdown(summary: dict, names: list[str], labels: list[str]) -> str:
    lines = ["Studies: " + "; ".join(f"{k + 1} = {lab}" for k, lab in enumerate(labels)), "",
             f"Aged models with {', '.join(names)} of their young model (not re-optimised):", "",
             "| | " + " | ".join(AGED) + " |", "|---|---|---|"]
    s = summary
    lines.append("| fall | " + " | ".join(f"{s[a]['fell']}/{s[a]['n']}" for a in AGED) + " |")
    lines.append("| walk within 0.05 m/s of the target | "
                 + " | ".join(f"{s[a]['on_target']}/{s[a]['n']}" for a in AGED) + " |")

    def mean(x: float | None) -> str:
        return "–" if x is None else f"{x:.1f}"

    lines.append("| confirmed of 23 by those, before → after | " + " | ".join(
        f"{mean(s[a]['mean_before'])} → {mean(s[a]['mean_after'])}" for a in AGED) + " |")
    lines += ["", "| trend | aged-1.0 before → after | aged-1.3 before → after |",
              "|---|---|---|"]
    for m in s[AGED[0]]["trends"]:
        cells = [f"{s[a]['trends'][m][0]} → {s[a]['trends'][m][1]} of {s[a]['on_target']}"
                 for a in AGED]
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    from runner import study_labels

    from geyer_env.controllers.params import REFLEX_NAMES

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("studies", nargs="+", help="study folders")
    p.add_argument("--names", nargs="+", required=True, metavar="PARAM",
                   help="reflex parameters to take from the young set")
    p.add_argument("--duration", type=float, default=60.0, help="walk duration [s]")
    p.add_argument("--out", default="runs/restore_reflexes", help="output folder")
    p.add_argument("--label", action="append", default=None, help="a label per study")
    p.add_argument("--json", default=None, help="also write the results as JSON here")
    a = p.parse_args(argv)
    unknown = [n for n in a.names if n not in REFLEX_NAMES]
    if unknown:
        p.error(f"--names: unknown reflex parameter {unknown[0]!r}; allowed: "
                + ", ".join(REFLEX_NAMES))
    labels = study_labels(p, a, a.studies)
    out = Path(a.out).resolve()
    results = [restore(load(s), k + 1, a.names, a.duration, out)
               for k, s in enumerate(a.studies)]
    summary = summarise(results)
    md = markdown(summary, a.names, labels)
    (out / "summary.md").write_text(md + "\n")
    print(md)
    if a.json:
        Path(a.json).write_text(json.dumps({"labels": labels, "names": a.names,
                                            "results": results, "summary": summary},
                                           indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
