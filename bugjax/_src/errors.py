"""The one error type the CLI turns into a one-line message and exit status 2."""
import difflib


class BugjaxError(ValueError):
    """Bad user input: unknown name, out-of-range value, unreadable file, invalid model.

    The message is one line that names the problem and, where possible, the fix.
    """


def closest(name: str, choices) -> str:
    """' (did you mean X?)' for the closest of ``choices`` to ``name``, or ''."""

    match = difflib.get_close_matches(str(name), [str(c) for c in choices], n=1, cutoff=0.5)
    return f" (did you mean {match[0]!r}?)" if match else ""


def lookup(registry: dict, name: str, what: str):
    """``registry[name]`` or a BugjaxError that lists the choices and suggests the closest."""
    try:
        return registry[name]
    except KeyError:
        known = ", ".join(sorted(map(str, registry)))
        raise BugjaxError(f"unknown {what} {name!r}{closest(name, registry)}; known: {known}") from None
