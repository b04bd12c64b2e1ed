"""``python -m rlviz``: rlviz's command line (see :mod:`rlviz.reproduction.cli`)."""

import sys

from rlviz.reproduction.cli import main

if __name__ == "__main__":
    if sys.argv[1:2] == ["exercises"]:  # the lessons' exercises (rlviz.exercises.cli)
        from rlviz.exercises.cli import main as exercises_main

        sys.exit(exercises_main(sys.argv[2:]))
    sys.exit(main())
