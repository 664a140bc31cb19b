"""``python -m mecanum``: the same as the ``mecanum`` console script."""

import sys

from .cli import main

sys.exit(main())
