import sys

from bugjax.cli import main

sys.exit(main())
