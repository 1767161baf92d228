"""``python -m granlmp.cli``: the granlmp command."""

from . import process_main

if __name__ == "__main__":   # imported (by the API reference's builder, say), it runs nothing
    process_main()
