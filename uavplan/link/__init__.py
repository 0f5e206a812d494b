"""Talking to vehicles: connection URLs, the mission protocol, upload and verification."""
