"""The ``parksuite`` command line (:mod:`.main`), one module per command; shared options and
checks in :mod:`.common`, the text summaries in :mod:`.text`."""

from parksuite.experiments.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
