"""bugjax: bug algorithms for robot navigation on MuJoCo physics, vmapped in JAX."""

__version__ = "0.1.0"


def _source_tree_packages() -> None:
    """Make ``bugjax.models`` and ``bugjax.experiments`` importable when ``bugjax`` is imported
    from a source checkout rather than an install (a ``python -c`` or Ray worker started in the
    checkout, or the checkout on ``PYTHONPATH``): pyproject maps them to the top-level ``models/``
    and ``experiments/`` folders, which only an install (wheel or editable) puts in place."""
    import importlib.util
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    for name in ("models", "experiments"):
        full = f"{__name__}.{name}"
        init = root / name / "__init__.py"
        if full in sys.modules or (Path(__file__).parent / name).exists() or not init.is_file():
            continue
        spec = importlib.util.spec_from_file_location(full, init, submodule_search_locations=[str(init.parent)])
        module = importlib.util.module_from_spec(spec)
        sys.modules[full] = module
        spec.loader.exec_module(module)


_source_tree_packages()
