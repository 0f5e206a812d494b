"""Planners: routes, profiles and swarms in the local frame."""
