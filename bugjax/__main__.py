"""``python -m bugjax``: the console script."""

import sys

from bugjax._src.cli import main

sys.exit(main())
