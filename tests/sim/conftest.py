"""The simulation tests' helper module beside this file (sim_bodies) on the path."""

from __future__ import annotations

import os
import sys

_HERE = os.path.dirname(__file__)
if _HERE not in sys.path:  # for the helper module beside this file (sim_bodies)
    sys.path.insert(0, _HERE)
