"""Rewrite the stored reference decks of the presets (default run settings).

Run only after a deliberate change to the decks, and read the diff
(``git diff tests/static/decks``) command by command before committing it:
these files are what test_deck.py holds the renderer to.

    python tests/static/decks/regenerate.py
"""

from pathlib import Path

from granlmp import PRESETS, RunSettings, preset, render_deck

here = Path(__file__).parent
for name in PRESETS:
    deck = render_deck(preset(name), RunSettings())
    deck.write(here / name, overwrite=True)
    print(f"wrote {here / name}")
