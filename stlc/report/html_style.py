"""The HTML report's one style sheet (inline: the page makes no request) and its
Content-Security-Policy. Screen and A4 print; verdict colours always come with a word and a symbol."""

CSP = "default-src 'none'; style-src 'unsafe-inline'; img-src data:; font-src data:"

STYLE = """
:root { --ink: #1f2328; --muted: #59636e; --rule: #d1d9e0; --holds: #1a7f37; --holds-bg: #dafbe1;
  --fails: #cf222e; --fails-bg: #ffebe9; --inc: #7d4e00; --inc-bg: #fff8c5; --mono: ui-monospace, "DejaVu Sans Mono",
  Menlo, Consolas, monospace; }
* { box-sizing: border-box; }
html { color: var(--ink); background: #fff; font: 15px/1.45 system-ui, "DejaVu Sans", "Segoe UI", Arial, sans-serif; }
body { margin: 0; }
main { max-width: 1000px; margin: 0 auto; padding: 24px 28px 48px; }
h1 { font-size: 1.6em; margin: 0 0 4px; }
h2 { font-size: 1.2em; margin: 28px 0 8px; padding-bottom: 3px; border-bottom: 1px solid var(--rule); }
h3 { font-size: 1.02em; margin: 16px 0 6px; }
p.sub { color: var(--muted); margin: 0 0 12px; }
code, pre, .mono { font-family: var(--mono); font-size: 0.88em; }
pre { background: #f6f8fa; border: 1px solid var(--rule); padding: 8px 10px; overflow-x: auto; white-space: pre-wrap;
  word-break: break-all; }
table { border-collapse: collapse; width: 100%; margin: 6px 0 10px; font-size: 0.92em; }
th, td { border: 1px solid var(--rule); padding: 4px 7px; text-align: left; vertical-align: top; }
th { background: #f6f8fa; font-weight: 600; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
table.kv th { width: 11em; }
.banner { display: grid; gap: 8px; margin: 8px 0 4px; }
.verdict-box { border: 2px solid; border-radius: 6px; padding: 10px 14px; display: flex; gap: 12px; align-items: baseline; }
.verdict-box .big { font-size: 1.35em; font-weight: 700; min-width: 1.2em; text-align: center; }
.verdict-box p { margin: 2px 0 0; }
.holds { color: var(--holds); } .fails { color: var(--fails); } .inconclusive { color: var(--inc); }
.verdict-box.holds { background: var(--holds-bg); border-color: var(--holds); }
.verdict-box.fails { background: var(--fails-bg); border-color: var(--fails); }
.verdict-box.inconclusive { background: var(--inc-bg); border-color: var(--inc); }
.verdict-box .what { color: var(--ink); }
td.v { font-weight: 600; white-space: nowrap; }
th.src { font-weight: 600; } th.src code { white-space: pre-wrap; font-weight: 400; word-break: break-word; }
td.when { white-space: nowrap; font-variant-numeric: tabular-nums; }
table.data { font-size: 0.84em; } table.data td, table.data th { padding: 3px 5px; }
table.data.wide { font-size: 0.76em; } table.data.wide td, table.data.wide th { padding: 2px 3px; }
.spec { border: 1px solid var(--rule); background: #fbfcfd; font-family: var(--mono); font-size: 0.85em;
  padding: 6px 0; overflow-x: auto; }
.spec .l { display: grid; grid-template-columns: 3.2em 1fr; }
.spec .n { color: var(--muted); text-align: right; padding-right: 10px; user-select: none; }
.spec .t { white-space: pre-wrap; word-break: break-word; padding-right: 8px; }
.spec mark { color: inherit; border-radius: 2px; padding: 0 1px; }
.spec mark.holds { background: var(--holds-bg); border-bottom: 2px solid var(--holds); }
.spec mark.fails { background: var(--fails-bg); border-bottom: 2px solid var(--fails); }
.spec mark.inconclusive { background: var(--inc-bg); border-bottom: 2px dashed var(--inc); }
.spec .tag { font-family: system-ui, sans-serif; font-size: 0.85em; font-weight: 600; margin-left: 8px; }
.spec .diag { margin: 2px 10px 4px 3.2em; padding: 3px 8px; border-left: 3px solid var(--inc); background: var(--inc-bg);
  font-family: system-ui, sans-serif; }
.spec .diag.error { border-color: var(--fails); background: var(--fails-bg); }
.spec .c { color: #6e7781; }
figure { margin: 12px 0 18px; break-inside: avoid; page-break-inside: avoid; }
figure svg { width: 100%; height: auto; display: block; }
figcaption { color: var(--muted); font-size: 0.9em; margin-top: 4px; }
details { margin: 8px 0; } summary { cursor: pointer; color: var(--muted); }
.legend { font-size: 0.85em; color: var(--muted); }
.failure { white-space: pre-wrap; }
footer { margin-top: 32px; color: var(--muted); font-size: 0.85em; border-top: 1px solid var(--rule); padding-top: 6px; }
@page { size: A4; margin: 14mm 12mm 16mm; }
@media print {
  html { font-size: 9.5pt; }
  main { max-width: none; padding: 0; }
  h2 { break-after: avoid; page-break-after: avoid; }
  table, .verdict-box, figure, .spec .l { break-inside: avoid; page-break-inside: avoid; }
  .verdict-box, .spec mark, th { -webkit-print-color-adjust: exact; print-color-adjust: exact; }
  summary { display: none; }
}
@media (max-width: 640px) { main { padding: 12px; } }
"""
