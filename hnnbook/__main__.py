"""``python -m hnnbook``: see :mod:`hnnbook.cli`."""

import sys

from hnnbook.cli import main

sys.exit(main())
