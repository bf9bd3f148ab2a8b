"""``python -m cocarry``: the same command line as the installed ``cocarry`` entry point."""

import sys

from cocarry.cli import main

sys.exit(main())
