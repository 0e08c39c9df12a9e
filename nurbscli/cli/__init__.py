"""The command line."""

from nurbscli.cli.main import main

__all__ = ["main"]
