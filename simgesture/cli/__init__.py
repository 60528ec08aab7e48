"""The ``simgesture`` command: the parser, one module per command and their shared helpers."""

from simgesture.cli.main import main

__all__ = ["main"]
