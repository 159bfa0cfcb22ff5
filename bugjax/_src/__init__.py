"""bugjax internals. Everything under ``bugjax._src`` is private: the public API is the ``bugjax``
package (``bugjax.__all__``) and the plug-in API it re-exports."""

__version__ = "0.1.0"
