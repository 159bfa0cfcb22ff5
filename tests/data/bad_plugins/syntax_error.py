"""A plug-in with a syntax error."""

def leave(params, state, obs ctx):
    return ctx.free
