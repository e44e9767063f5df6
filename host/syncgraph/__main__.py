"""``python -m syncgraph``: the same as the ``syncgraph`` console script."""

import sys

from syncgraph.cli import main

sys.exit(main())
