"""The ``parksuite`` command line (:mod:`.commands`), one module per command; shared options and
checks in :mod:`.common`, the text summaries in :mod:`.text`.

:func:`main` here is the console script's entry: it takes SIGINT and SIGTERM as Ctrl-C from the
first moment (:mod:`parksuite.models.process.interrupts`) and only then imports the commands
(numpy and the suite's own modules; scipy, osqp, numba, MuJoCo and matplotlib load when a command
first uses them, :class:`parksuite.models.deferred.Deferred`), so that a signal while they load
ends the command with one line, exit 130, and no traceback."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from parksuite.models.process.interrupts import held, interrupts_raise


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``parksuite`` command with ``argv`` (default ``sys.argv[1:]``); its exit code."""
    with interrupts_raise():
        try:
            with held():  # an interrupt while the commands load waits for them
                from parksuite.experiments.cli.commands import main as run
            return run(argv)
        except KeyboardInterrupt:  # before the command's own handling was in place
            sys.stderr.write("parksuite: interrupted\n")
            return 130


def __getattr__(name: str):
    if name == "build_parser":
        from parksuite.experiments.cli.commands import build_parser
        return build_parser
    raise AttributeError(name)


__all__ = ["build_parser", "main"]
