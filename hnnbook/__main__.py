"""``python -m hnnbook``: see :mod:`hnnbook.cli`. The top-level ``--help`` and ``--version`` are
answered from :mod:`hnnbook.cli_parser` alone, before anything heavy is imported."""

import sys

if sys.argv[1:2] in (["-h"], ["--help"], ["--version"]):
    from hnnbook.cli_parser import parser

    parser().parse_args(sys.argv[1:])  # prints and exits

from hnnbook.cli import main  # noqa: E402 (after the fast path)

sys.exit(main())
