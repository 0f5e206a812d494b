"""Connection URLs as users know them from MAVProxy/QGC, checked and translated.

Accepted forms::

    udpin:HOST:PORT     listen on HOST:PORT (e.g. udpin:0.0.0.0:14550)
    udpout:HOST:PORT    send to HOST:PORT first (e.g. udpout:127.0.0.1:14550)
    tcp:HOST:PORT       connect to a TCP server (e.g. SITL on tcp:127.0.0.1:5760)
    /dev/ttyUSB0        a serial device; the baud rate comes from ``--baud``

MAVSDK-style ``udpin://``, ``udpout://``, ``tcpout://`` (or ``tcp://``) and
``serial://DEVICE:BAUD`` are accepted too.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..errors import InputError

NETWORK_SCHEMES = ("udpin", "udpout", "tcp")
_HOST = re.compile(r"^[A-Za-z0-9]([A-Za-z0-9.\-]*[A-Za-z0-9])?$")


@dataclass(frozen=True)
class LinkUrl:
    """A parsed connection: ``scheme`` is udpin, udpout, tcp or serial."""

    scheme: str
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = 57600

    def pymavlink_device(self) -> str:
        """The device string ``pymavlink.mavutil.mavlink_connection`` expects."""
        if self.scheme == "serial":
            return self.device
        return f"{self.scheme}:{self.host}:{self.port}"

    def mavsdk_url(self) -> str:
        """The connection URL ``Mavsdk.add_any_connection`` expects."""
        if self.scheme == "serial":
            return f"serial://{self.device}:{self.baud}"
        scheme = "tcpout" if self.scheme == "tcp" else self.scheme
        return f"{scheme}://{self.host}:{self.port}"

    def __str__(self) -> str:
        return self.device if self.scheme == "serial" else self.pymavlink_device()


def parse_url(text: str, baud: int = 57600) -> LinkUrl:
    """Parse a connection URL; raise :class:`InputError` with a one-line reason."""
    raw = text.strip()
    scheme, sep, rest = raw.partition(":")
    if sep and rest.startswith("//"):
        rest = rest[2:]
        scheme = {"tcpout": "tcp"}.get(scheme, scheme)
    if scheme == "serial" and sep:
        device, _, rate = rest.rpartition(":")
        return _serial(device or rest, int(rate) if rate.isdigit() and device else baud, raw)
    if raw.startswith("/") or re.match(r"^COM\d+$", raw, re.IGNORECASE):
        return _serial(raw, baud, raw)
    if scheme not in NETWORK_SCHEMES or not sep:
        raise InputError(
            f"malformed connection URL {raw!r}: use udpin:HOST:PORT, udpout:HOST:PORT,"
            " tcp:HOST:PORT or a serial device such as /dev/ttyUSB0"
        )
    host, sep, port_text = rest.rpartition(":")
    if not sep or not _HOST.match(host):
        raise InputError(f"malformed connection URL {raw!r}: expected {scheme}:HOST:PORT")
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise InputError(f"malformed connection URL {raw!r}: port must be 1-65535")
    return LinkUrl(scheme=scheme, host=host, port=int(port_text), baud=baud)


def _serial(device: str, baud: int, raw: str) -> LinkUrl:
    if baud <= 0:
        raise InputError(f"malformed connection URL {raw!r}: baud rate must be positive")
    return LinkUrl(scheme="serial", device=device, baud=baud)
