"""``python -m suite.cli``: the same as the ``reach`` command."""

import sys

from suite.cli import main

sys.exit(main())
