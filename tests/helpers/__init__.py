"""Helpers shared by the test folders (importable as ``helpers``; tests/ is on the path)."""
