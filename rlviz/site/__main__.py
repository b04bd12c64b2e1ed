"""``python -m rlviz.site --lessons lessons --out build/site``."""

import sys

from rlviz.site.pages import main

sys.exit(main())
