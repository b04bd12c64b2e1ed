"""``python -m rlviz``: rlviz's command line (see :mod:`rlviz.reproduction.cli`)."""

import sys

from rlviz.reproduction.cli import main

if __name__ == "__main__":
    sys.exit(main())
