"""Build the tradespace explorer: one self-contained HTML page from one or more results
directories written by ``rovsim tradespace ... --out DIR`` or ``rovsim run ... --out DIR``.

The page (History, Detail, Comparison, Trends, Inputs; docs/explorer.md) embeds the
results as JSON with its CSS and JavaScript inline, loads nothing from the network and
works when opened from disk.  ``--serve`` also serves it on 127.0.0.1 and opens a browser.

Examples:
  rovsim explore out/baseline out/sigma20 --out explorer.html
  rovsim explore out/baseline --serve
"""

from __future__ import annotations

HELP = "build the tradespace explorer web page (self-contained HTML) from results directories"


def add_arguments(p) -> None:
    p.add_argument("results", nargs="+", metavar="RESULTS_DIR",
                   help="a directory holding tradespace.json or run.json (or the JSON file itself); one trace per directory")
    p.add_argument("--out", default="explorer.html", metavar="FILE", help="page to write (default: explorer.html)")
    p.add_argument("--label", action="append", default=None, metavar="NAME",
                   help="legend name of each RESULTS_DIR, in order; give it once per directory (default: directory names)")
    p.add_argument("--title", default=None, help="page title")
    p.add_argument("--serve", action="store_true", help="serve the page on http://127.0.0.1 and open a browser (Ctrl-C stops)")
    p.add_argument("--port", type=int, default=0, metavar="N", help="port for --serve (default 0: any free port)")
    p.add_argument("--no-browser", action="store_true", help="with --serve: do not open a browser")


def run(args) -> int:
    from rovsim.report import explore as ex

    page = ex.build_page(args.results, labels=args.label, title=args.title)
    path = page.write(args.out)
    n_teams = sum(len(r.teams) for r in page.runs)
    print(f"wrote {path}: {len(page.runs)} run(s), {n_teams} team entries "
          f"({', '.join(f'{r.label} [{r.kind}]' for r in page.runs)})")
    if args.serve:
        server = ex.make_server(page.html.encode("utf-8"), port=args.port)
        ex.serve(server, open_browser=not args.no_browser)
    return 0
