"""hri: log replay and offline analysis of a human-robot-interaction safety system."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("hri")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
