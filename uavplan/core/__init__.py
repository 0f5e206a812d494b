"""Shared helpers every stage may use: errors, atomic files, JSON field reading."""
