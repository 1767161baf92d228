"""``python -m granlmp.cli``: the granlmp command."""

import sys

from . import main

if __name__ == "__main__":   # imported (by the API reference's builder, say), it runs nothing
    sys.exit(main())
