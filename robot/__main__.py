"""``python -m robot`` is the ``fuzzy-skills`` command."""

import sys

from .cli import main

sys.exit(main())
