"""``python -m mecanum.cli``: the same as the ``mecanum`` console script."""

import sys

from . import main

sys.exit(main())
