"""`bugjax arena`: generate or import arenas and write MJCF/PNG/JSON/mesh."""


def register(sub):
    p = sub.add_parser("arena", help="generate arenas (or import a ROS map) and write MJCF, PNG, JSON, mesh")
    p.set_defaults(func=lambda args: 0)
