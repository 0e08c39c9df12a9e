"""The command line: one module per command, options declared once (``options``).

``main`` (the entry point) renders every failure as one ``error:`` line with
its exit code; ``app.build_app`` assembles the Typer app.
"""

from nurbscli.cli.main import main

__all__ = ["main"]
