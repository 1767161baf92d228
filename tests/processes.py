"""Starting the command as a user's terminal does, for the tests that signal it.

A process started from a shell without job control (a background job, some CI runners) inherits SIGINT as
ignored, and Python then leaves it ignored: Ctrl-C would reach nothing. The tests that send SIGINT start the
command with SIGINT at its default, as a terminal starts it."""

from __future__ import annotations

import signal


def sigint_as_in_a_terminal() -> None:
    """``preexec_fn`` of a subprocess: SIGINT at its default (Python installs its own handler then)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
