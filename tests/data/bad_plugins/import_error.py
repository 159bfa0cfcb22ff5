"""A plug-in that raises while importing."""

raise ImportError("needs a package that is not installed")
