"""Figures of damperlab results (matplotlib, an optional dependency imported by each function)."""
