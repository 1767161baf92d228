"""``python -m granlmp.cli``: the granlmp command."""

import sys

from . import main

sys.exit(main())
