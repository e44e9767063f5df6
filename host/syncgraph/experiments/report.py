"""report.md and report.html: the protocol, our numbers beside the paper's on both plants, the
sensitivity scans, and every figure.

Each comparison is computed from the results (see :mod:`.verdicts`), never typed in: the paper's
claim and value, ours on the realistic and on the ideal plant, the verdict of the stated test,
and the reason computed from the run when they differ. What was fitted is listed apart.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any

from . import MODULES, experiment
from .rules import FITTED
from ..plots import caption
from .verdicts import Row, comparisons, verdict


def _plant_rows(by_plant: dict[str, dict[str, dict[str, Any]]]) -> list[tuple[str, Row, dict[str, Row]]]:
    """(experiment, first plant's row, rows by plant) for every claim, in order."""
    per = {p: comparisons(rs) for p, rs in by_plant.items()}
    plants = list(by_plant)
    out = []
    for name in MODULES:
        first = next((per[p][name] for p in plants if name in per[p]), None)
        if first is None:
            continue
        for i, row in enumerate(first):
            out.append((name, row, {p: per[p][name][i] for p in plants if name in per[p] and i < len(per[p][name])}))
    return out


def write_report(out: Path, by_plant: dict[str, dict[str, dict[str, Any]]], meta: dict[str, Any]) -> tuple[Path, Path]:
    """Write report.md and report.html in ``out``; return their paths."""
    plants = list(by_plant)
    main = by_plant.get("realistic") or next(iter(by_plant.values()))
    b: list[tuple[Any, ...]] = [("h1", "syncgraph: the paper's experiments on the emulator")]
    b.append(("p", f"{'Quick' if meta.get('quick') else 'Full'} run, seed {meta.get('seed')}, {meta.get('jobs')} "
                   f"parallel processes: {meta['wall_s']:.1f} s wall clock for {meta['device_s']:.0f} s of device "
                   f"time, on the plants: {', '.join(plants)}. "
                   + ("--quick keeps every window, settle time and threshold of the protocol and runs fewer trials "
                      "(and the sweep every other k, the scans at the ends of their ranges only)."
                      if meta.get("quick") else "")))
    b.append(("h2", "Independent trials behind each number"))
    b.append(("table", ["experiment", "figure", "trials", "why this count"],
              [(n, experiment(n).PAPER, r.get("trials", "?"), r.get("trials_reason", "")) for n, r in main.items()]))
    b.append(("p", "Every trial is a fresh emulator with its own seed (its own legs' spread, start angles and radio) "
                   "and, unless the protocol says otherwise, its own natural-frequency draw; confidence intervals "
                   "are 95 % t-intervals over these trials."))
    b.append(("h2", "Fitted, not predicted"))
    b.append(("p", "Fitted (agreement there is by construction): " + "; ".join(f"{k}: {v}" for k, v in FITTED.items())
              + ". Every other comparison below is a prediction. The ideal plant (a linear leg, no dead zone, no "
                "per-leg spread) runs every experiment beside the realistic one, so effects of the motor model "
                "show as differences between the two columns."))
    rows = _plant_rows(by_plant)
    agree = {p: sum(1 for _, _, rs in rows if p in rs and rs[p].ok) for p in plants}
    b.append(("h2", "Our numbers beside the paper's"))
    b.append(("p", "; ".join(f"{p} plant: {agree[p]} of {sum(1 for _, _, rs in rows if p in rs)} agree" for p in plants)
              + ". Each row's test is stated; the reason beside a 'differs' is computed from the run."))
    head = ["experiment", "claim", "fit or prediction", "paper"]
    for p in plants:
        head += [f"ours ({p})", f"verdict ({p})"]
    head += ["test", "why it differs"]
    table = []
    for name, row, rs in rows:
        cells = [name, row.claim, row.kind, row.paper]
        for p in plants:
            r = rs.get(p)
            cells += [r.ours if r else "-", verdict(r.ok) if r else "-"]
        why = "; ".join(f"{p}: {rs[p].why}" for p in plants if p in rs and rs[p].why)
        table.append(tuple(cells + [row.test, why]))
    b.append(("table", head, table))
    b.append(("h2", "Which of the paper's conclusions the emulator supports"))
    concl = []
    for name, r in main.items():
        mod = experiment(name)
        if not hasattr(mod, "holds"):
            continue
        claim = " ".join((mod.holds.__doc__ or "").split()).replace("The paper's conclusion: ", "")
        cells = [name, mod.PAPER, claim]
        cells += [("supported" if mod.holds(by_plant[p][name]) else "not supported") if name in by_plant[p] else "-"
                  for p in plants]
        cells.append(" ".join(f"{e['parameter']}: {e['summary']}." for e in r.get("sensitivity", [])) or "-")
        concl.append(tuple(cells))
    b.append(("table", ["experiment", "figure", "conclusion (test)", *[f"{p} plant" for p in plants],
                        "sensitivity (realistic plant)"], concl))
    b.append(("h2", "Sensitivity: where the paper's conclusions hold and where they flip"))
    any_scan = False
    for name, r in main.items():
        for e in r.get("sensitivity", []):
            any_scan = True
            b.append(("p", f"{name}, {e['parameter']} (rule: {e['default']}): the conclusion {e['summary']}. "
                           f"Metric: {e['metric']}. {e.get('note', '')}"))
            b.append(("table", [e["parameter"], e["metric"], "conclusion holds", "trials"],
                      [(v, _num(x), "yes" if h else "no", t) for v, x, h, t in
                       zip(e["values"], e["results"], e["conclusion_holds"], e["trials"])]))
        img = out / "realistic" / name / "sensitivity.png"
        if img.exists():
            b.append(("img", img.relative_to(out).as_posix(), f"{name}: headline against each scanned parameter "
                                                              "(filled: the paper's conclusion holds)"))
    if not any_scan:
        b.append(("p", "No scans in this run."))
    for name in main:
        mod = experiment(name)
        b.append(("h2", f"{name} ({mod.PAPER})"))
        doc = (mod.__doc__ or "").strip().split("\n\n")
        if len(doc) > 1:
            b.append(("p", " ".join(doc[1].split())))
        proto = main[name].get("protocol", {})
        b.append(("table", ["parameter", "value", "source", "reason"],
                  [(k, v["value"], v["source"], v["reason"]) for k, v in proto.items()]))
        for p in plants:
            if name not in by_plant[p]:
                continue
            for img in sorted((out / p / name).glob("*.png")):
                if img.stem == "sensitivity":
                    continue
                b.append(("img", img.relative_to(out).as_posix(),
                          f"{caption(img.stem)} {p.capitalize()} plant, "
                          f"{by_plant[p][name].get('trials', '?')} independent trials."))
    md = out / "report.md"
    md.write_text(_markdown(b), encoding="utf-8")
    ht = out / "report.html"
    ht.write_text(_html(b), encoding="utf-8")
    return md, ht


def _num(x: Any) -> str:
    return "n/a" if x is None else (f"{x:.3g}" if isinstance(x, float) else str(x))


def _cell_md(s: Any) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def _markdown(blocks: list[tuple[Any, ...]]) -> str:
    out = []
    for b in blocks:
        if b[0] == "h1":
            out.append(f"# {b[1]}\n")
        elif b[0] == "h2":
            out.append(f"## {b[1]}\n")
        elif b[0] == "p":
            out.append(f"{b[1]}\n")
        elif b[0] == "img":
            out.append(f"![{b[2]}]({b[1]})\n\n*{b[2]}*\n")
        elif b[0] == "table":
            out.append("| " + " | ".join(b[1]) + " |")
            out.append("|" + "---|" * len(b[1]))
            out += ["| " + " | ".join(_cell_md(c) for c in row) + " |" for row in b[2]]
            out.append("")
    return "\n".join(out) + "\n"


def _html(blocks: list[tuple[Any, ...]]) -> str:
    e = html.escape
    body = []
    for b in blocks:
        if b[0] in ("h1", "h2"):
            body.append(f"<{b[0]}>{e(b[1])}</{b[0]}>")
        elif b[0] == "p":
            body.append(f"<p>{e(b[1])}</p>")
        elif b[0] == "img":
            body.append(f'<figure><img src="{e(b[1])}" alt="{e(b[2])}"><figcaption>{e(b[2])}</figcaption></figure>')
        elif b[0] == "table":
            head = "".join(f"<th>{e(h)}</th>" for h in b[1])
            rows = "".join("<tr>" + "".join(f'<td class="{e(str(c))}">{e(str(c))}</td>' for c in row) + "</tr>"
                           for row in b[2])
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
    style = ("body{font-family:sans-serif;max-width:1300px;margin:auto;padding:1em}table{border-collapse:collapse}"
             "td,th{border:1px solid #ccc;padding:4px 6px;font-size:13px;vertical-align:top}"
             "td.agree{background:#e8f6e8}td.differs{background:#fbeaea}img{max-width:100%}")
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>syncgraph report</title><style>{style}</style>"
            f"</head><body>{''.join(body)}</body></html>\n")


__all__ = ["write_report", "MODULES"]
