"""Example plugins (load them by path, FILE.py:ATTR, or as module:ATTR from the repository root)."""
