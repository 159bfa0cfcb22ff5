"""`bugjax demo`: the README's main command on its embedded default."""

from __future__ import annotations


def register(sub):
    p = sub.add_parser("demo", help="run the embedded default job and print where its results went")
    p.add_argument("--out", default="bugjax-demo", help="output folder (default: ./bugjax-demo)")
    p.add_argument("--force", action="store_true", help="overwrite existing results")
    p.set_defaults(func=run)


def run(args) -> int:
    from bugjax.errors import BugjaxError

    raise BugjaxError("the demo job is being assembled; see README")
