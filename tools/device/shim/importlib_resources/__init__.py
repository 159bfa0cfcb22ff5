from importlib.resources import *  # noqa
from importlib.resources import files, as_file  # noqa
