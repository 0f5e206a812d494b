"""MAVLink 2 signing keys from a file.

A key file holds the 32-byte secret key either as exactly 32 raw bytes, or as 64
hexadecimal digits (surrounding whitespace ignored), e.g. made with
``python -c "import os; print(os.urandom(32).hex())" > drone.key``.
"""

from __future__ import annotations

from pathlib import Path

from ..core.errors import InputError

KEY_BYTES = 32


def read_signing_key(path: str | Path) -> bytes:
    """The 32-byte secret key in ``path``; :class:`InputError` if unreadable or malformed."""
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise InputError(f"{path}: cannot read signing key: {err.strerror or err}") from None
    if len(data) == KEY_BYTES:
        return data
    text = data.strip()
    if len(text) == 2 * KEY_BYTES:
        try:
            return bytes.fromhex(text.decode("ascii"))
        except (UnicodeDecodeError, ValueError):
            pass
    raise InputError(
        f"{path}: a signing key file holds 32 raw bytes or 64 hex digits"
        f" ({len(data)} bytes found)"
    )
