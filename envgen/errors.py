"""The error envgen raises for bad input; the bugjax CLI turns it into exit status 2."""


class ArenaError(ValueError):
    """Bad arena input: an invalid spec, a malformed arena file or map, too many walls, no path.

    The message is one line that names the problem and, where possible, the fix. ``envgen`` does
    not import ``bugjax``; the ``bugjax`` CLI reports it like ``bugjax._src.errors.BugjaxError``.
    """
