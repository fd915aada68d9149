"""``python -m hri_tools``: the ``hri`` console script.

The one place the library reaches the click front end (``cli``); it is the
program's entry point, not library code, and tests/test_style.py allows it by name.
"""

from cli.main import main

if __name__ == "__main__":
    main()
