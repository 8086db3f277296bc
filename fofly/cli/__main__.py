"""``python -m fofly.cli``: the ``fofly`` command."""

import sys

from . import main

sys.exit(main())
