"""``python -m pamident.cli``: the command line."""

import sys

from pamident.cli import main

sys.exit(main())
