"""The built-in algorithms, one module each: the rule and its source in the docstring, and
``SPEC = AlgorithmSpec(...)``. The registry (``bugjax._src.control.registry``) lists them in id
order; this package imports nothing.
"""
