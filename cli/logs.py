"""Placeholder: this command group is not built yet."""

from __future__ import annotations

COMMANDS: list = []
