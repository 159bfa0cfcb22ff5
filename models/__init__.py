"""MJCF assets, installed as ``bugjax.models``; read them with ``importlib.resources``."""
