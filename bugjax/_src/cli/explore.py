"""`bugjax explore DIR [DIR...]`: a local web page from the sweeps' tables to the replay of any
episode (overview, episode table, paired view, sweep comparison, MuJoCo C replays), or with
`--html FILE` the overview as one self-contained HTML file."""

from __future__ import annotations

import sys
from pathlib import Path

from bugjax._src import limits
from bugjax._src.errors import BugjaxError

LOCAL = "127.0.0.1"


def register(p):
    p.description = ("Serve the sweeps in DIR on 127.0.0.1 and open the browser: each sweep's config and counts, "
                     "success and lengths against the swept axes, the paper's findings, every episode (filter, "
                     "sort, paired view of two algorithms, two sweeps compared); a click replays an episode on "
                     "MuJoCo C with its recorded settings.")
    p.add_argument("dirs", nargs="+", metavar="DIR", help="sweep folder(s), or a folder holding sweep folders")
    p.add_argument("--port", type=int, default=8050, help="port to listen on (default 8050)")
    p.add_argument("--host", default=LOCAL,
                   help="address to listen on (default 127.0.0.1; any other makes the page reachable from elsewhere)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    p.add_argument("--html", metavar="FILE", help="write the overview to one self-contained HTML file and exit")
    p.add_argument("--force", action="store_true", help="replace an existing --html file")
    p.add_argument("--allow-other-versions", action="store_true",
                   help="open sweeps run by another code version than this bugjax (their replays may differ)")
    p.set_defaults(func=run)


def run(args) -> int:
    limits.bound(args.port, "--port", 65535, lo=1)
    try:  # the optional extra `explore` (Dash, DuckDB, Plotly): its one import
        from bugjax._src.explore import export, server
        from bugjax._src.explore.app import Explorer
        from bugjax._src.explore.query import Catalog
    except ModuleNotFoundError as exc:
        raise BugjaxError(f"bugjax explore needs {exc.name}, which is not installed: pip install 'bugjax[explore]'") \
            from None
    catalog = Catalog.open([Path(d) for d in args.dirs], allow_other_versions=args.allow_other_versions)
    if args.html:
        path = export.write(catalog, Path(args.html), force=args.force)
        print(f"wrote {path}", file=sys.stderr)
        return 0
    explorer = Explorer(catalog)
    bound = server.bind(explorer.app.server, args.host, args.port)
    explorer.findings.start()
    server.serve(bound, args.host, open_browser=not args.no_browser)
    return 0
