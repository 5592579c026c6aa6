"""``python -m gjmctl``: the command line, :func:`gjmctl.cli.main` (exit statuses there)."""

import sys

from gjmctl.cli import main

if __name__ == "__main__":
    sys.exit(main())
