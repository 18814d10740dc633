"""``python -m adjconf``: the command line."""

import sys

from adjconf.cli import main

sys.exit(main())
