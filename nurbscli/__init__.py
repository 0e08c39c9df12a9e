"""nurbscli: a command-line trajectory compiler for robot manipulators."""

__version__ = "0.1.0"
