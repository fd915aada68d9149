"""``python -m hri_tools``: the distribution's ``hri`` console script.

The library does not import the click front end: it loads whatever the installed
distribution registers as its ``hri`` console script (``[project.scripts]`` in
pyproject.toml) and runs it.
"""

from __future__ import annotations

import sys
from importlib.metadata import entry_points


def main() -> None:
    """Run the ``hri`` console script of the installed distribution."""
    found = entry_points(group="console_scripts", name="hri")
    if not found:
        sys.exit("hri: error: no 'hri' console script installed (run scripts/setup.sh)")
    next(iter(found)).load()()


if __name__ == "__main__":
    main()
