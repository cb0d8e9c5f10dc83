"""``python -m railbook``: the same as the ``railbook`` command."""

import sys

from .cli import main

sys.exit(main())
