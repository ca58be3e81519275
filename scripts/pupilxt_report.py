#!/usr/bin/python3
"""One self-contained HTML page summarising a `pupilxt rank` (or `pupilxt evaluate`) JSON.

    pupilxt_report.py RANK.json -o report.html [--top K]

The page needs nothing outside itself: figures are SVG data URIs (an <img> keeps each figure's
SVG ids apart from the others'), CSS and the table-sorting script are inline.
"""
import argparse
import base64
import html
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pupilxt_plot as plot  # noqa: E402

PROGRAM = "pupilxt report"

CSS = """
body { font-family: sans-serif; margin: 2em auto; max-width: 1200px; color: #222; }
h1 { font-size: 1.8em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: .2em; }
table { border-collapse: collapse; margin: .5em 0 1.5em; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: left; font-size: .95em; }
th { background: #eef; }
table.sortable th { cursor: pointer; user-select: none; }
table.sortable th[aria-sort=ascending]::after { content: " \\25B2"; }
table.sortable th[aria-sort=descending]::after { content: " \\25BC"; }
tr.verified td:last-child { font-weight: bold; color: #1a7f37; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 1em 0; } figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { color: #555; font-size: .9em; }
"""

# Sorts the ranking by the clicked column (numbers, position lists or text; again to reverse).
# Marks the page ready so a headless browser test can tell the script ran to the end.
JS = """
(function () {
  "use strict";
  var table = document.getElementById("ranking");
  var heads = table.tHead.rows[0].cells;
  function key(row, col, type) {
    var cell = row.cells[col];
    var text = cell.hasAttribute("data-sort") ? cell.getAttribute("data-sort") : cell.textContent;
    if (type === "number") { var x = parseFloat(text); return isNaN(x) ? Infinity : x; }
    if (type === "list") { return JSON.parse(text); }
    return text.toLowerCase();
  }
  function compare(a, b) {
    if (Array.isArray(a)) {
      for (var i = 0; i < Math.min(a.length, b.length); i++) {
        if (a[i] !== b[i]) { return a[i] < b[i] ? -1 : 1; }
      }
      return a.length - b.length;
    }
    return a < b ? -1 : (a > b ? 1 : 0);
  }
  function sortBy(col) {
    var th = heads[col], type = th.getAttribute("data-type") || "text";
    var dir = th.getAttribute("aria-sort") === "ascending" ? -1 : 1;
    var body = table.tBodies[0];
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (a, b) { return dir * compare(key(a, col, type), key(b, col, type)); });
    rows.forEach(function (r) { body.appendChild(r); });
    Array.prototype.forEach.call(heads, function (h) { h.removeAttribute("aria-sort"); });
    th.setAttribute("aria-sort", dir === 1 ? "ascending" : "descending");
  }
  Array.prototype.forEach.call(heads, function (th, col) {
    th.addEventListener("click", function () { sortBy(col); });
  });
  document.body.dataset.ready = "1";
})();
"""


# ---------------------------------------------------------------- small HTML helpers
def esc(value):
    return html.escape(str(value), quote=True)


def text_of(value):
    """Table text of a JSON value: lists joined, None as an em dash, floats short."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return ", ".join(text_of(v) for v in value)
    return str(value)


def kv_table(mapping, cls="kv"):
    rows = "".join(f"<tr><th>{esc(k)}</th><td>{esc(text_of(v))}</td></tr>"
                   for k, v in mapping.items())
    return f'<table class="{cls}"><tbody>{rows}</tbody></table>'


def records_table(records):
    """A table of dicts whose columns are their keys in order of first appearance."""
    columns = list(dict.fromkeys(k for r in records for k in r))
    head = "".join(f"<th>{esc(c)}</th>" for c in columns)
    rows = "".join("<tr>" + "".join(f"<td>{esc(text_of(r.get(c)))}</td>" for c in columns)
                   + "</tr>" for r in records)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>"


def figure_html(fig, caption):
    data = base64.b64encode(plot.figure_bytes(fig, "svg")).decode("ascii")
    return (f'<figure><img alt="{esc(caption)}" src="data:image/svg+xml;base64,{data}">'
            f"<figcaption>{esc(caption)}</figcaption></figure>")


# ---------------------------------------------------------------- the ranking table
COLUMNS = [("rank", "number"), ("positions", "list"), ("length", "number"),
           ("worst ΔV²", "number"), ("worst baseline", "text"), ("method", "text")]


def sci(value, err=None):
    text = f"{value:.3e}"
    return text + (f" ± {err:.1e}" if err else "")


def row_cells(entry, fallback_rank):
    """The (sort key, text) of every column for one ranking entry."""
    positions = [float(p) for p in plot.positions_of(entry)]
    worst = plot.need(entry, "worst")
    delta = plot.number(plot.need(worst, "delta_v2", "worst"), "delta_v2")
    err = plot.number(worst.get("delta_v2_stderr", 0.0), "delta_v2_stderr")
    f = worst.get("spatial_frequency")
    where = plot.beams_label(plot.need(worst, "beams", "worst")) + (
        f" ({plot.fmt(f)})" if f is not None else "")
    if worst.get("condition_name"):
        where += f", {worst['condition_name']}"
    method = entry.get("method") or ("verified" if entry.get("verified") else "evaluated")
    rank = entry.get("rank", fallback_rank)
    length = entry.get("layout", {}).get("length", positions[-1] - positions[0])
    return [(rank, str(rank)), (json.dumps(positions), plot.fmt_list(positions)),
            (length, plot.fmt(float(length))), (delta, sci(delta, err)), (where, where),
            (method, method)]


def ranking_table(entries):
    head = "".join(f'<th data-type="{t}" scope="col">{esc(name)}</th>' for name, t in COLUMNS)
    rows = []
    for n, entry in enumerate(entries):
        cells = row_cells(entry, n + 1)
        tds = "".join(f'<td data-sort="{esc(k)}"{" class=num" if t == "number" else ""}>'
                      f"{esc(v)}</td>" for (k, v), (_, t) in zip(cells, COLUMNS))
        cls = "candidate verified" if cells[-1][1] == "verified" else "candidate"
        rows.append(f'<tr class="{cls}">{tds}</tr>')
    return (f'<table id="ranking" class="sortable"><thead><tr>{head}</tr></thead>'
            f"<tbody>{''.join(rows)}</tbody></table>")


# ---------------------------------------------------------------- per-layout sections
def layout_section(doc, index, entry):
    """Layout picture, ΔV² breakdown and (when simulated in full) the V² curves."""
    rank = entry.get("rank", index + 1)
    positions = plot.fmt_list(plot.positions_of(entry))
    parts = [f'<section class="layout" id="layout-{index + 1}">',
             f"<h3>rank {esc(rank)}: {esc(positions)}</h3>",
             figure_html(plot.figure_layout(plot.extract_layout(doc, index)),
                         f"layout {positions}: beams, stops and baselines; MTF term reaches"),
             figure_html(plot.figure_evaluate(plot.extract_breakdown(doc, index)),
                         "ΔV² of each baseline by source")]
    if entry.get("curves"):  # screened entries carry an empty list
        parts.append(figure_html(plot.figure_curve(plot.extract_curves(doc, index)),
                                 "measured V² against spatial frequency, per condition"))
    else:
        parts.append("<p>screened only: no full-simulation V² curve.</p>")
    if isinstance(entry.get("provenance"), dict):
        parts.append(kv_table(entry["provenance"]))
    parts.append("</section>")
    return "".join(parts)


# ---------------------------------------------------------------- the page
def entries_of(doc):
    if "ranking" in doc:
        entries = doc["ranking"]
        if not isinstance(entries, list) or not entries:
            raise plot.Missing("'ranking' is empty")
        return entries
    plot.need(doc, "baselines")  # an evaluate JSON: one row
    return [doc]


def provenance(doc):
    info = {"program version": (doc.get("program") or {}).get("version")}
    run = doc.get("screening") or doc.get("simulation") or {}
    info.update({k: run.get(k) for k in ("seed", "realisations", "bins", "pupil_px", "image_grid",
                                        "mode", "cache", "cached", "seconds") if k in run})
    if "candidates" in doc:
        info["candidates screened"] = doc["candidates"]
    return info


def build_page(doc, source, top):
    entries = entries_of(doc)
    is_rank = "ranking" in doc
    title = "pupilxt rank report" if is_rank else "pupilxt evaluate report"
    body = [f"<h1>{esc(title)}</h1>",
            f"<p>from <code>{esc(os.path.basename(source))}</code></p>"]
    if isinstance(doc.get("query"), dict):
        body += ["<h2>Query</h2>", kv_table(doc["query"])]
    if isinstance(doc.get("conditions"), list) and doc["conditions"]:
        body += ["<h2>Conditions</h2>", records_table(doc["conditions"])]
    body += ["<h2>Ranking</h2>",
             "<p>Click a column header to sort (again to reverse).</p>", ranking_table(entries)]
    if is_rank and doc.get("all_candidates"):
        body.append(figure_html(plot.figure_rank(plot.extract_rank(doc)),
                                "worst ΔV² against layout length, all candidates"))
    shown = entries[:top]
    if shown:
        body.append(f"<h2>Top {len(shown)}</h2>")
        body += [layout_section(doc, k, e) for k, e in enumerate(shown)]
    body += ["<h2>Provenance</h2>", kv_table(provenance(doc))]
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{esc(title)}</title><style>{CSS}</style></head>\n<body>\n"
            + "\n".join(body) + f"\n<script>{JS}</script>\n</body></html>\n")


def parse_args(argv):
    p = argparse.ArgumentParser(prog=PROGRAM, description=__doc__.splitlines()[0])
    p.add_argument("input", metavar="RANK.json")
    p.add_argument("-o", "--output", required=True, metavar="report.html")
    p.add_argument("--top", type=int, default=3, help="layouts shown in detail (default 3)")
    args = p.parse_args(argv)
    if args.top < 0:
        p.error("--top must be >= 0")
    return args


def main(argv=None):
    args = parse_args(argv)
    try:
        plot.check_output_folder(args.output)
        try:
            doc = plot.load_json(args.input)
            page = plot.with_file(args.input, build_page, doc, args.input, args.top)
        except RecursionError:
            # json.load (and the table builders) recurse once per level of nesting.
            raise plot.InputError(args.input, "nested too deeply (a pupilxt JSON is a few levels deep)") from None
        plot.write_atomic(args.output, page.encode("utf-8"))
    except plot.InputError as exc:
        print(exc.line(PROGRAM), file=sys.stderr)
        return exc.status
    return 0


if __name__ == "__main__":
    sys.exit(main())
