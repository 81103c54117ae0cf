"""`render_html(report) -> str`: one self-contained HTML page of a `stlc.report.document.Report`.

No network: styles inline, figures inline SVG, no script, and a Content-Security-Policy that
forbids every request, so the file opens the same from an e-mail attachment. Numbers are
rounded for reading; each carries its exact value in a title attribute, the requirement cells
also as data attributes (data-robustness, data-verdict) for tools, and an "exact values"
section lists them all. Verdicts are words and symbols, not only colours.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from stlc.report.document import FAILS, HOLDS, INCONCLUSIVE, Cell, Figure, Note, Report, TableSection
from stlc.report.html_style import CSP, STYLE
from stlc.report.html_svg import inline_svg, strip_svg
from stlc.report.html_text import SYMBOL, WORD, esc, exact, model_label, num, rounded, seconds

COMPACT_FROM = 3  # models from which the requirement table has one cell per model (A4 width)


def _verdict_cell(verdict: str, model: str) -> str:
    return (f'<td class="v {verdict}" data-model="{esc(model)}" data-verdict="{verdict}">'
            f'<span aria-hidden="true">{SYMBOL[verdict]}</span> {WORD[verdict]}</td>')


# ---- sections ---------------------------------------------------------------------------------


def _banner(rep: Report) -> str:
    boxes = []
    if rep.failure:
        boxes.append(f'<div class="verdict-box inconclusive" data-model="*" data-verdict="{INCONCLUSIVE}" role="status">'
                     f'<span class="big" aria-hidden="true">?</span><div><strong>Inconclusive: {esc(rep.failure)}</strong>'
                     + (f'<pre class="failure">{esc(rep.details)}</pre>' if rep.details else "") + "</div></div>")
    for model in rep.models if not rep.failure else ():
        v = rep.model_verdict(model)
        rows = rep.requirements
        held = sum(r.verdict(model) == HOLDS for r in rows)
        worst = [(r.results[model].robustness - r.results[model].margin, r.name, r.results[model])
                 for r in rows if model in r.results and math.isfinite(r.results[model].robustness)]
        detail = f"{held} of {len(rows)} requirements hold"
        if worst:
            slack, name, res = min(worst)
            detail += f"; smallest robustness {num(res.robustness, sign=True)} ({esc(name)})"
            if res.margin:
                detail += f", margin {num(res.margin)}"
        failing = [r.name for r in rows if r.verdict(model) == FAILS]
        if failing:
            detail += "; fails: " + ", ".join(f"<strong>{esc(n)}</strong>" for n in failing)
        extra = rep.extra.get(model, "")
        boxes.append(f'<div class="verdict-box {v}" data-model="{esc(model)}" data-verdict="{v}" role="status">'
                     f'<span class="big" aria-hidden="true">{SYMBOL[v]}</span><div>'
                     f'<strong>{esc(model_label(model, dict(rep.labels)))}: {WORD[v].upper()}</strong>'
                     f'<p class="what">{detail}</p>' + (f'<p class="what">{esc(extra)}</p>' if extra else "")
                     + "</div></div>")
    return '<section aria-labelledby="h-verdict"><h2 id="h-verdict">Verdict</h2><div class="banner">' + "".join(boxes) + "</div></section>"


def _provenance(rep: Report) -> str:
    rows = [f'<tr><th scope="row">{esc(f.role)}</th><td><code>{esc(f.path)}</code><br>'
            f'<span class="mono legend">sha256 {esc(f.sha256 or "(unreadable)")}</span></td></tr>' for f in rep.inputs]
    sets = " ".join(f"{k}={v}" for k, v in rep.sets.items())
    rows.append(f'<tr><th scope="row">--set</th><td>{"<code>" + esc(sets) + "</code>" if sets else "none"}</td></tr>')
    if rep.solver.get("name"):
        settings = ", ".join(f"{k} {v}" for k, v in (rep.solver.get("settings") or {}).items())
        rows.append(f'<tr><th scope="row">solver</th><td>{esc(rep.solver["name"])}'
                    + (f" ({esc(settings)})" if settings else "") + "</td></tr>")
    rows.append(f'<tr><th scope="row">stlc</th><td>{esc(rep.version)}</td></tr>')
    rows.append(f'<tr><th scope="row">date</th><td>{esc(rep.created)}</td></tr>')
    rows.append(f'<tr><th scope="row">folder</th><td><code>{esc(rep.cwd)}</code></td></tr>')
    return ('<section aria-labelledby="h-prov"><h2 id="h-prov">Provenance</h2><table class="kv">' + "".join(rows)
            + '</table><p>To reproduce (from the folder above):</p>'
            f'<pre><code>{esc(rep.reproduce)}</code></pre></section>')


def _requirements(rep: Report) -> str:
    if not rep.requirements:
        return ""
    models = rep.models
    labels = dict(rep.labels)
    compact = len(models) >= COMPACT_FROM
    # The source under the name, and worst time over first violation: two models fit an A4 width;
    # from three on, one cell per model (robustness over verdict), the times in the exact values.
    span = "" if compact else ' rowspan="2"'
    head = [f'<th scope="col"{span}>requirement and its source</th>']
    sub = []
    for m in models:
        if compact:
            head.append(f'<th scope="col" class="num">{esc(model_label(m, labels))}</th>')
            continue
        head.append(f'<th scope="colgroup" colspan="3">{esc(model_label(m, labels))}</th>')
        sub += ['<th scope="col" class="num">robustness</th>', '<th scope="col">verdict</th>',
                '<th scope="col">worst t<br>first violation</th>']
    body = []
    for row in rep.requirements:
        cells = [f'<th scope="row" id="req-{esc(row.name)}" class="src">{esc(row.name)}'
                 + (f' <span class="legend">(line {row.line})</span>' if row.line else "")
                 + f'<br><code>{esc(row.text)}</code></th>']
        for m in models:
            r = row.results.get(m)
            if r is None:
                if compact:
                    cells.append(f'<td class="v rob {INCONCLUSIVE} num" data-model="{esc(m)}" data-robustness="" '
                                 f'data-verdict="{INCONCLUSIVE}">–<br><span aria-hidden="true">{SYMBOL[INCONCLUSIVE]}'
                                 f"</span> {WORD[INCONCLUSIVE]}</td>")
                    continue
                cells += [f'<td class="num" data-model="{esc(m)}" data-robustness="">–</td>',
                          _verdict_cell(INCONCLUSIVE, m), "<td>–</td>"]
                continue
            margin = f'<br><span class="legend">margin {num(r.margin)}</span>' if r.margin else ""
            if compact:
                cells.append(f'<td class="v rob {r.verdict} num" data-model="{esc(m)}" '
                             f'data-robustness="{esc(exact(r.robustness))}" data-verdict="{r.verdict}">'
                             f'{num(r.robustness, sign=True)}{margin}<br><span aria-hidden="true">{SYMBOL[r.verdict]}'
                             f"</span> {WORD[r.verdict]}</td>")
                continue
            fv = "" if r.first_violation is None else (
                f'<br><span class="fails">{seconds(r.first_violation[0])} – {seconds(r.first_violation[1])}</span>')
            cells += [f'<td class="num rob" data-model="{esc(m)}" data-robustness="{esc(exact(r.robustness))}">'
                      f"{num(r.robustness, sign=True)}{margin}</td>",
                      _verdict_cell(r.verdict, m), f'<td class="when">{seconds(r.worst_time)}{fv}</td>']
        body.append(f'<tr data-requirement="{esc(row.name)}">' + "".join(cells) + "</tr>")
    note = rep.results_note or (
        "Robustness: how far the requirement is from failing, in the unit of its signal "
        "(negative: it fails by that much). Worst t: the sample that sets it; under it, in red, the first "
        "violation: the first run of samples where it fails. Hover a number for its exact value.")
    rows_head = "<tr>" + "".join(head) + "</tr>" + ("<tr>" + "".join(sub) + "</tr>" if sub else "")
    return ('<section aria-labelledby="h-req"><h2 id="h-req">Requirements</h2><table class="reqs"><thead>'
            + rows_head + "</thead><tbody>" + "".join(body)
            + f'</tbody></table><p class="legend">{esc(note)}</p></section>')


def _cell(c: Cell) -> str:
    cls = " ".join(x for x in ("num" if c.number else "", f"v {c.verdict}" if c.verdict else "") if x)
    attrs = "".join(f' data-{esc(k)}="{esc(v)}"' for k, v in c.data.items())
    title = f' title="{esc(c.exact)}"' if c.exact else ""
    mark = f'<span aria-hidden="true">{SYMBOL[c.verdict]}</span> ' if c.verdict else ""
    klass = f' class="{cls}"' if cls else ""
    return f"<td{klass}{attrs}{title}>{mark}{esc(c.text)}</td>"


def _table_section(t: TableSection, index: int) -> str:
    sid = f"h-table{index}"
    head = "".join(f'<th scope="col">{esc(c)}</th>' for c in t.columns)
    body = "".join("<tr>" + "".join(_cell(c) for c in row) + "</tr>" for row in t.rows)
    more = (f"<p>{t.total - len(t.rows)} more rows are not listed ({t.total} in all).</p>"
            if t.total > len(t.rows) else "")
    note = f'<p class="legend">{esc(t.note)}</p>' if t.note else ""
    return (f'<section aria-labelledby="{sid}"><h2 id="{sid}">{esc(t.heading)}</h2>{note}'
            f'<table class="data{" wide" if len(t.columns) > 8 else ""}" data-table="{esc(t.key)}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody>'
            f"</table>{more}</section>")


def _spec(rep: Report) -> str:
    if not rep.spec_text:
        return ""
    text = rep.spec_text
    owner = [-1] * len(text)
    for i, row in enumerate(rep.requirements):
        for k in range(max(0, row.start), min(len(text), row.end)):
            owner[k] = i
    notes_at: dict[int, list[Note]] = {}
    for n in rep.notes:
        notes_at.setdefault(n.line, []).append(n)
    out = []
    offset = 0
    for lineno, line in enumerate(text.split("\n"), 1):
        parts = []
        k = 0
        tags = []
        while k < len(line):
            o = owner[offset + k]
            j = k
            while j < len(line) and owner[offset + j] == o:
                j += 1
            chunk = esc(line[k:j])
            if o < 0:
                hash_at = line[k:j].find("#")
                if hash_at >= 0:  # a comment: muted
                    chunk = esc(line[k:k + hash_at]) + f'<span class="c">{esc(line[k + hash_at:j])}</span>'
                parts.append(chunk)
            else:
                row = rep.requirements[o]
                verdicts = {m: row.verdict(m) for m in rep.models}
                v = _combined(verdicts.values()) if not rep.failure else INCONCLUSIVE
                title = "; ".join(f"{model_label(m, dict(rep.labels))}: {WORD[x]}" for m, x in verdicts.items())
                parts.append(f'<mark class="{v}" title="{esc(row.name)}: {esc(title)}">{chunk}</mark>')
                if offset + j >= row.end:  # the requirement ends here: say its verdict in words
                    tags.append(f'<span class="tag {v}"><span aria-hidden="true">{SYMBOL[v]}</span> {esc(row.name)} '
                                f"{WORD[v]}</span>")
            k = j
        diags = "".join(f'<div class="diag {esc(n.severity)}" role="note"><strong>{esc(n.severity)}'
                        f'{" " + esc(n.code) if n.code else ""}</strong>'
                        f'{f" (column {n.col})" if n.col else ""}: {esc(n.message)}</div>' for n in notes_at.get(lineno, []))
        out.append(f'<div class="l"><span class="n">{lineno}</span><span class="t">{"".join(parts) or " "}'
                   f'{"".join(dict.fromkeys(tags))}</span></div>{diags}')
        offset += len(line) + 1
    unplaced = [n for n in rep.notes if n.line <= 0]
    extra = "".join(f'<div class="diag {esc(n.severity)}" role="note"><strong>{esc(n.severity)} {esc(n.code)}</strong>: '
                    f"{esc(n.message)}</div>" for n in unplaced)
    return ('<section aria-labelledby="h-spec"><h2 id="h-spec">Specification</h2>'
            f'<p class="legend">Each requirement is marked by its verdict (on every model: fails if it fails on one); '
            f"the checker's warnings are shown under their line.</p>"
            f'<div class="spec" role="region" aria-label="spec source">{"".join(out)}{extra}</div></section>')


def _combined(verdicts: Iterable[str]) -> str:
    vs = set(verdicts)
    if FAILS in vs:
        return FAILS
    if INCONCLUSIVE in vs or not vs:
        return INCONCLUSIVE
    return HOLDS


def _schedule(rep: Report) -> str:
    if not rep.strips:
        return ""
    rows = "".join(
        f"<tr><th scope=\"row\">{esc(s.name)}</th><td class=\"num\">{sum(b - a + 1 for a, b in s.runs)}</td><td>"
        + (", ".join(f"{rep.t0 + a * rep.ts:.6g}–{rep.t0 + (b + 1) * rep.ts:.6g}" for a, b in s.runs) or "never")
        + "</td></tr>" for s in rep.strips)
    obj = ""
    if rep.objective:
        o = rep.objective
        obj = (f"<p>Cost {num(o.get('cost'))} (effort {esc(o.get('effort'))} steps, "
               f"{esc(o.get('startups'))} start-ups){esc(o.get('mode', ''))}.</p>")
    return ('<section aria-labelledby="h-sched"><h2 id="h-sched">Schedule</h2>' + obj
            + f'<figure>{strip_svg(rep.strips, rep.ts, rep.t0)}<figcaption>Support on per input (green), '
            f"ts = {rep.ts:g} s; hover a bar for its interval.</figcaption></figure>"
            f'<details><summary>On-intervals [s] of each input</summary><table><thead><tr><th scope="col">input</th>'
            f'<th scope="col" class="num">on steps</th><th scope="col">intervals [s]</th></tr></thead><tbody>{rows}'
            "</tbody></table></details></section>")


def _figures(figs: Sequence[Figure], heading: str = "Signals") -> str:
    if not figs:
        return ""
    items = "".join(f"<figure>{inline_svg(f.svg, f.alt, f'fig{i}')}<figcaption>{esc(f.caption)}</figcaption></figure>"
                    for i, f in enumerate(figs, 1))
    return f'<section aria-labelledby="h-fig"><h2 id="h-fig">{esc(heading)}</h2>{items}</section>'


def _solver(rep: Report) -> str:
    sv, m = rep.solver, rep.model_size
    if not sv and not m:
        return ""
    rows = []
    if m:
        ints = f", {m['integers']} integer" if m.get("integers") else ""
        rows.append(f'<tr><th scope="row">model</th><td>{esc(m.get("variables", "?"))} variables '
                    f'({esc(m.get("binaries", 0))} binary{esc(ints)}), {esc(m.get("constraints", "?"))} constraints, '
                    f'{esc(m.get("nonzeros", "?"))} nonzeros</td></tr>')
    if sv:
        rows.append(f'<tr><th scope="row">status</th><td><strong>{esc(sv.get("status", "?"))}</strong></td></tr>')
        gap = sv.get("gap")
        rows.append(f'<tr><th scope="row">gap</th><td>{"–" if gap is None else num(100 * float(gap), 4, unit="%")}</td></tr>')
        if sv.get("bound") is not None:
            rows.append(f'<tr><th scope="row">bound</th><td>{num(float(sv["bound"]), 8)}</td></tr>')
        times = ", ".join(f"{k} {num(float(v), 3, unit='s')}" for k, v in (sv.get("times") or {}).items() if v is not None)
        if times:
            rows.append(f'<tr><th scope="row">times</th><td>{times}</td></tr>')
        if sv.get("detail"):
            rows.append(f'<tr><th scope="row">solver says</th><td>{esc(sv["detail"])}</td></tr>')
    return ('<section aria-labelledby="h-solve"><h2 id="h-solve">Model and solve</h2><table class="kv">'
            + "".join(rows) + "</table></section>")


def _margin(rep: Report) -> str:
    if not rep.margin_steps:
        return ""
    rows = []
    for i, s in enumerate(rep.margin_steps, 1):
        margins = ", ".join(f"{k} {rounded(v)}" for k, v in s.margins.items() if v) or "none"
        v = {"pass": HOLDS, "fail": FAILS}.get(s.verdict, INCONCLUSIVE)
        rows.append(f'<tr><td class="num">{i}</td><td>{esc(s.phase)}</td><td>{esc(margins)}</td><td>{esc(s.status)}</td>'
                    f'<td class="num">{num(s.objective, 6)}</td><td class="num">{num(s.worst, sign=True)}</td>'
                    f'<td class="v {v}"><span aria-hidden="true">{SYMBOL[v]}</span> {esc(s.verdict)}</td></tr>')
    return ('<section aria-labelledby="h-margin"><h2 id="h-margin">Margin search</h2><table><thead><tr>'
            '<th scope="col" class="num">#</th><th scope="col">phase</th><th scope="col">margins</th>'
            '<th scope="col">status</th><th scope="col" class="num">cost</th>'
            '<th scope="col" class="num">worst robustness</th><th scope="col">verdict</th></tr></thead><tbody>'
            + "".join(rows) + f"</tbody></table><p>{esc(rep.margin_summary)}</p></section>")


def _trace(rep: Report) -> str:
    if not rep.trace:
        return ""
    tr = rep.trace
    head = (f"<p><code>{esc(tr.get('path', ''))}</code>: {esc(tr.get('samples'))} samples, ts = {num(tr.get('ts'), 6)} s, "
            f"from {num(tr.get('t0'), 6)} s to {num(tr.get('t_end'), 6)} s"
            + (" (resampled)" if tr.get("resampled") else "") + ".</p>")
    stats = "".join(f'<tr><th scope="row">{esc(s.name)}</th><td>{esc(s.unit) or "–"}</td><td class="num">{num(s.minimum)}</td>'
                    f'<td class="num">{seconds(s.t_min)}</td><td class="num">{num(s.maximum)}</td>'
                    f'<td class="num">{seconds(s.t_max)}</td><td class="num">{num(s.mean)}</td>'
                    f'<td class="num">{num(s.final)}</td></tr>' for s in rep.stats)
    table = ('<h3>Signals the spec reads</h3><table><thead><tr><th scope="col">signal</th><th scope="col">unit</th>'
             '<th scope="col" class="num">min</th><th scope="col" class="num">at</th><th scope="col" class="num">max</th>'
             '<th scope="col" class="num">at</th><th scope="col" class="num">mean</th><th scope="col" class="num">last</th>'
             f"</tr></thead><tbody>{stats}</tbody></table>")
    if rep.intervals_total:
        rows = "".join(f'<tr data-requirement="{esc(iv.requirement)}"><td>{esc(iv.requirement)}</td>'
                       f'<td class="num">{seconds(iv.start)}</td><td class="num">{seconds(iv.end)}</td>'
                       f'<td class="num">{seconds(iv.duration)}</td></tr>' for iv in rep.intervals)
        more = (f"<p>{rep.intervals_total - len(rep.intervals)} more intervals are not listed "
                f"({rep.intervals_total} in all).</p>" if rep.intervals_total > len(rep.intervals) else "")
        fails = ('<h3>Failing intervals</h3><p class="legend">Runs of samples where a failing requirement\'s body '
                 "fails (first and last sample).</p><table><thead><tr><th scope=\"col\">requirement</th>"
                 '<th scope="col" class="num">from</th><th scope="col" class="num">to</th>'
                 f'<th scope="col" class="num">duration</th></tr></thead><tbody>{rows}</tbody></table>{more}')
    else:
        fails = "<h3>Failing intervals</h3><p>None: no requirement fails on this trace.</p>"
    return f'<section aria-labelledby="h-trace"><h2 id="h-trace">Trace</h2>{head}{table}{fails}</section>'


def _exact(rep: Report) -> str:
    if not rep.requirements:
        return ""
    rows = []
    for row in rep.requirements:
        for m, r in row.results.items():
            fv = "–" if r.first_violation is None else f"{exact(r.first_violation[0])} .. {exact(r.first_violation[1])}"
            rows.append(f"<tr><td>{esc(row.name)}</td><td>{esc(m)}</td><td class=\"mono\">{esc(exact(r.robustness))}</td>"
                        f'<td class="mono">{esc(exact(r.margin))}</td><td class="mono">{esc(exact(r.worst_time))}</td>'
                        f'<td class="mono">{esc(fv)}</td></tr>')
    return ('<details><summary>Exact values</summary><table><thead><tr><th scope="col">requirement</th>'
            '<th scope="col">model</th><th scope="col">robustness</th><th scope="col">margin</th>'
            '<th scope="col">worst t [s]</th><th scope="col">first violation [s]</th></tr></thead><tbody>'
            + "".join(rows) + "</tbody></table></details>")


def render_html(rep: Report) -> str:
    """The whole page. Pure: the same Report gives the same text."""
    title = f"stlc {rep.command}: {rep.title}"
    overall = _combined(rep.model_verdict(m) for m in rep.models) if rep.models and not rep.failure else INCONCLUSIVE
    body = "".join([
        f'<header><h1>{esc(rep.title)}</h1><p class="sub">stlc {esc(rep.command)} report · '
        f'<span class="{overall}">{SYMBOL[overall]} {WORD[overall]}</span> · {esc(rep.created)}</p></header>',
        _banner(rep), _provenance(rep), _requirements(rep), _exact(rep), _spec(rep),
        *(_table_section(t, i) for i, t in enumerate(rep.tables, 1)), _schedule(rep),
        _figures(rep.figures, rep.figures_heading), _trace(rep), _solver(rep), _margin(rep),
        f"<footer>Written by stlc {esc(rep.version)}. Self-contained: no scripts, no network.</footer>",
    ])
    return ("<!DOCTYPE html>\n"
            f'<html lang="en"><head><meta charset="utf-8">'
            f'<meta http-equiv="Content-Security-Policy" content="{CSP}">'
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            f'<meta name="generator" content="stlc {esc(rep.version)}">'
            f"<title>{esc(title)}</title><style>{STYLE}</style></head>"
            f'<body data-overall="{overall}"><main>{body}</main></body></html>\n')

