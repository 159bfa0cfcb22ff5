"""The study's sweep configs, installed as package data ``bugjax.experiments`` (``*.toml``)."""
