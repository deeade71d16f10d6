"""The report: ``report.md`` and ``report.html`` (self-contained but for the figure files
beside it) from the :class:`~analysis.analyze.Findings`. One list of blocks is rendered
twice, so both always say the same."""

from __future__ import annotations

import html
import re
from collections import defaultdict
from pathlib import Path

__all__ = ["write_report"]

PAPER_TABLE_I = (
    "Paper, Table I (24 h per run, 10 runs): male SMAC **0.0070**, Spearmint 0.0120, TPE "
    "<u>0.0080</u>, truth 0.0036; female **0.0045**, 0.0093, <u>0.0047</u>, 0.0025; sheep "
    "**0.0077**, 0.0123, <u>0.0090</u>, 0.0061, manual 0.0165."
)
PAPER_TABLE_II = (
    "Paper, Table II (cm, mean/std/max): Eq. 3: male 2.09/0.92/4.17, female 2.68/1.78/5.75, "
    "sheep 9.81/4.45/18.86; Eq. 4: male 1.18/0.65/2.27, female 1.11/0.67/2.26, sheep "
    "8.15/4.06/11.88."
)


def _runs_table(f) -> str:
    rows = ["| set | optimizer | runs | finished | failed | unfinished | evaluations | "
            "crashed evaluations | optimizer time share |", "|" + "---|" * 9]  # fmt: skip
    for name, rs in f.sets.items():
        by_opt = defaultdict(list)
        for r in rs.runs:
            by_opt[r.spec.optimizer].append(r)
        for opt, runs in by_opt.items():
            status = [r.status for r in runs]
            evals = sum(len(r.records) for r in runs)
            crashed = sum(1 for r in runs for x in r.records if x["status"] != "ok")
            opt_t = sum(x["ask_time"] + x["tell_time"] for r in runs for x in r.records)
            ev_t = sum(x["wall_time"] for r in runs for x in r.records)
            share = opt_t / (opt_t + ev_t) if opt_t + ev_t > 0 else float("nan")
            rows.append(
                f"| {name} | {opt} | {len(runs)} | {status.count('finished')} | "
                f"{status.count('failed')} | {status.count('unfinished')} | {evals} | {crashed} "
                f"| {100 * share:.1f}% ({opt_t:.0f} s of {opt_t + ev_t:.0f} s) |"
            )
    return "\n".join(rows)


def _failures(f) -> list[str]:
    out = []
    for rs in f.sets.values():
        for r in rs.runs:
            if r.status == "failed":
                out.append(f"{r.spec.path}: {r.result.get('error')}")
    return out


def _environment(f) -> str:
    env = next(iter(f.sets.values())).runs[0].environment
    pk = env.get("packages", {})
    commit = env.get("commit") or "unknown"
    dirty = " (with uncommitted changes)" if env.get("dirty") else ""
    lines = [f"- host {env.get('host')}: {env.get('machine')}, {env.get('cpus')} cores, "
             f"{env.get('platform')}", f"- Python {env.get('python')}; commit {commit}{dirty}",
             "- " + ", ".join(f"{k} {v}" for k, v in pk.items() if v)]  # fmt: skip
    return "\n".join(lines)


def _figure(blocks, f, key, title):
    paths = f.files.get(key)
    if not paths:
        return
    png = next((p for p in paths if str(p).endswith(".png")), paths[0])
    others = [p.name for p in paths if p != png]
    blocks.append(("h3", title))
    blocks.append(("img", png.name, title))
    if key in f.captions:
        blocks.append(("p", f.captions[key]))
    if others:
        blocks.append(("p", "Also: " + ", ".join(others)))


def _beyond(b, f) -> None:
    """The measures beyond the paper: runtimes to loss targets, regret, critical
    differences, and seconds per evaluation."""
    b.append(("h2", "Beyond the paper: runtimes to targets, regret, ranks, seconds"))
    b.append(("p", "Numbers of this section: `measures.json`, `ert.csv`, `regret.csv`, "
              "`critical_difference.csv`, `timing.csv`."))  # fmt: skip
    _figure(b, f, "ecdf", "Runtimes to loss targets (ECDF)")
    if "ert_markdown" in f.numbers:
        b.append(("table", f.numbers["ert_markdown"]))
    else:
        b.append(("p", "No body with a known ground truth: no loss targets."))
    _figure(b, f, "regret", "Normalized regret")
    if "regret_markdown" in f.numbers:
        b.append(("table", f.numbers["regret_markdown"]))
    else:
        b.append(("p", "No body with random-search runs: no normalized regret."))
    b.append(("h3", "Critical differences"))
    paths = f.files.get("critical_difference")
    if paths:
        b.append(("img", next(p for p in paths if p.suffix == ".png").name, "critical differences"))
    if "critical_difference" in f.captions:
        b.append(("p", f.captions["critical_difference"]))
    b.append(("h3", "Seconds per evaluation"))
    if "timing_markdown" in f.numbers:
        b.append(("p", f.captions.get("timing", "")))
        b.append(("table", f.numbers["timing_markdown"]))


def _blocks(f) -> list[tuple]:
    b = [("h1", f"bonebench report: {f.root.name}")]
    n_runs = sum(len(s.runs) for s in f.sets.values())
    b.append(("p", (
        f"{n_runs} runs in {len(f.sets)} run sets, from `{f.root}`. Incumbent losses are "
        "validated on every recording of their set (Eq. 12); "
        f"{f.tracked_for_validation} (configuration, recording) evaluations were tracked for "
        "validation in this analysis, the rest came from the traces or the cache."
    )))  # fmt: skip
    b.append(("h2", "Runs"))
    b.append(("table", _runs_table(f)))
    fails = _failures(f)
    b.append(("p", f"Failed runs: {len(fails)}. Optimizer fallbacks: none (a failing "
              "optimizer fails its run; rerunning the study resumes it)."))  # fmt: skip
    for line in fails:
        b.append(("pre", line))
    b.append(("h2", "Fig. 2: incumbent loss over budget"))
    _figure(b, f, "fig2", "Fig. 2")
    b.append(("h2", "Table I: mean loss at the budget"))
    if "table1_markdown" in f.numbers:
        b.append(("table", f.numbers["table1_markdown"]))
    b.append(("p", PAPER_TABLE_I))
    b.append(("h2", "Table II: joint position difference to the truth"))
    if "table2_markdown" in f.numbers:
        b.append(("table", f.numbers["table2_markdown"]))
        runs = f.numbers.get("table2_runs", {})
        which = "; ".join(f"{d} {o}: {w}" for (d, o), w in runs.items())
        b.append(("p", "Skeletons: the best incumbent at the budget (validated loss) of each set's "
                  f"SMAC runs; {which}."))  # fmt: skip
    else:
        b.append(("p", "No SMAC run on a body with a known skeleton in this study."))
    b.append(("p", PAPER_TABLE_II))
    b.append(("h2", "Fig. 3: smoothness of the root velocity"))
    for key in sorted(k for k in f.files if k.startswith("fig3_")):
        _figure(b, f, key, f"Fig. 3, {key[5:]}")
    b.append(("h2", "Fig. 4: optimized start frame"))
    if not any(k.startswith("fig4_") for k in f.files):
        b.append(("p", "No start-frame run set in this study."))
    for key in sorted(k for k in f.files if k.startswith("fig4_")):
        _figure(b, f, key, f"Fig. 4, {key[5:]}")
    _beyond(b, f)
    b.append(("h2", "The best skeletons"))
    for key in sorted(k for k in f.files if k.startswith("pictures_")):
        b.append(("h3", key[9:]))
        for p in f.files[key]:
            if p.suffix == ".png":  # the viewer's page is named in its caption
                b.append(("img", p.name, p.stem))
        if f"viewer_{key[9:]}" in f.captions:
            b.append(("p", f.captions[f"viewer_{key[9:]}"]))
    b.append(("h2", "Software environment"))
    b.append(("p", _environment(f)))
    return b


def _md(blocks) -> str:
    out = []
    for kind, *rest in blocks:
        if kind in ("h1", "h2", "h3"):
            out.append("#" * int(kind[1]) + " " + rest[0])
        elif kind == "img":
            out.append(f"![{rest[1]}]({rest[0]})")
        elif kind == "pre":
            out.append(f"```\n{rest[0]}\n```")
        else:
            out.append(rest[0])
    return "\n\n".join(out) + "\n"


def _inline(text: str) -> str:
    """The few Markdown inline forms the blocks use, as HTML (<u> passes through)."""
    t = html.escape(text, quote=False).replace("&lt;u&gt;", "<u>").replace("&lt;/u&gt;", "</u>")
    t = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", t)
    t = re.sub(r"`(.+?)`", r"<code>\1</code>", t)
    return t


def _html_table(md: str) -> str:
    lines = [ln.strip() for ln in md.strip().splitlines() if ln.strip().startswith("|")]
    cells = [[c.strip() for c in ln.strip("|").split("|")] for ln in lines]
    rows = [c for c in cells if not all(re.fullmatch(r":?-+:?", x) for x in c if x)]
    head, body = rows[0], rows[1:]
    out = ["<table>", "<tr>" + "".join(f"<th>{_inline(c)}</th>" for c in head) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in body]
    return "\n".join(out + ["</table>"])


def _html(blocks, title) -> str:
    out = ["<!DOCTYPE html>", "<html><head><meta charset='utf-8'>",
           f"<title>{html.escape(title)}</title>",
           "<style>body{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em}"
           "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:2px 8px}"
           "img{max-width:100%}</style></head><body>"]  # fmt: skip
    for kind, *rest in blocks:
        if kind in ("h1", "h2", "h3"):
            out.append(f"<{kind}>{_inline(rest[0])}</{kind}>")
        elif kind == "img":
            out.append(f"<img src='{html.escape(rest[0])}' alt='{html.escape(rest[1])}'>")
        elif kind == "table":  # a caption line above the table may come with it
            text = [ln for ln in rest[0].splitlines() if ln.strip() and not ln.startswith("|")]
            out += [f"<p>{_inline(t)}</p>" for t in text]
            out.append(_html_table(rest[0]))
        elif kind == "pre":
            out.append(f"<pre>{html.escape(rest[0])}</pre>")
        else:
            paras = rest[0].split("\n")
            if all(p.startswith("- ") for p in paras):
                out.append("<ul>" + "".join(f"<li>{_inline(p[2:])}</li>" for p in paras) + "</ul>")
            else:
                out.append(f"<p>{_inline(rest[0])}</p>")
    return "\n".join(out + ["</body></html>"]) + "\n"


def write_report(f, out: Path) -> list[Path]:
    """``report.md`` and ``report.html`` in ``out`` (beside the figures they show)."""
    blocks = _blocks(f)
    md, page = out / "report.md", out / "report.html"
    md.write_text(_md(blocks))
    page.write_text(_html(blocks, f"bonebench report: {f.root.name}"))
    f.files["report"] = [md, page]
    return [md, page]
