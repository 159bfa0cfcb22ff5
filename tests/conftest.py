"""Test-session setup: the persistent compilation cache of the commands the tests run goes to a
temporary folder, never to the user's cache (``bugjax.compile_cache``)."""

import os
import shutil
import tempfile

from bugjax import compile_cache

_FOLDER = tempfile.mkdtemp(prefix="bugjax-test-cache-")


def pytest_configure(config):
    os.environ[compile_cache.ENV] = _FOLDER
    os.environ.pop(compile_cache.JAX_ENV, None)


def pytest_unconfigure(config):
    shutil.rmtree(_FOLDER, ignore_errors=True)
