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

from ..core.errors import InputError

NETWORK_SCHEMES = ("udpin", "udpout", "tcp")
_HOST = re.compile(r"^[A-Za-z0-9]([A-Za-z0-9.\-]*[A-Za-z0-9])?$")
MAX_HOST = 253  # characters in a DNS name (RFC 1035), each label at most 63
MAX_URL = 4096  # characters: PATH_MAX for a serial device, far beyond any host:port
MAX_BAUD = 10_000_000  # fastest UARTs telemetry radios and flight controllers use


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
    if len(raw) > MAX_URL:
        raise InputError(f"malformed connection URL {_shown(raw)}: {len(raw)} characters,"
                         f" at most {MAX_URL}")
    if not raw.isprintable():
        raise InputError(f"malformed connection URL {_shown(raw)}: control characters")
    scheme, sep, rest = raw.partition(":")
    if sep and rest.startswith("//"):
        rest = rest[2:]
        scheme = {"tcpout": "tcp"}.get(scheme, scheme)
    if scheme == "serial" and sep:
        device, _, rate = rest.rpartition(":")
        if device and rate.isdigit() and len(rate) > len(str(MAX_BAUD)):
            raise InputError(f"malformed connection URL {_shown(raw)}: baud rate must be"
                             f" 1-{MAX_BAUD}")
        return _serial(device or rest, int(rate) if rate.isdigit() and device else baud, raw)
    if raw.startswith("/") or re.match(r"^COM\d+$", raw, re.IGNORECASE):
        return _serial(raw, baud, raw)
    if scheme not in NETWORK_SCHEMES or not sep:
        raise InputError(
            f"malformed connection URL {_shown(raw)}: use udpin:HOST:PORT, udpout:HOST:PORT,"
            " tcp:HOST:PORT or a serial device such as /dev/ttyUSB0"
        )
    host, sep, port_text = rest.rpartition(":")
    if not sep or not _HOST.match(host):
        raise InputError(f"malformed connection URL {_shown(raw)}: expected {scheme}:HOST:PORT")
    if len(host) > MAX_HOST or any(len(label) > 63 for label in host.split(".")):
        raise InputError(f"malformed connection URL {_shown(raw)}: host name longer than"
                         f" {MAX_HOST} characters or a label longer than 63")
    if not port_text.isdigit() or len(port_text) > 5 or not 1 <= int(port_text) <= 65535:
        raise InputError(f"malformed connection URL {_shown(raw)}: port must be 1-65535")
    return LinkUrl(scheme=scheme, host=host, port=int(port_text), baud=baud)


def _serial(device: str, baud: int, raw: str) -> LinkUrl:
    if not 1 <= baud <= MAX_BAUD:
        raise InputError(f"malformed connection URL {_shown(raw)}: baud rate must be"
                         f" 1-{MAX_BAUD}")
    if "\x00" in device:
        raise InputError(f"malformed connection URL {_shown(raw)}: NUL in the device name")
    return LinkUrl(scheme="serial", device=device, baud=baud)


def _shown(raw: str, limit: int = 80) -> str:
    """``raw`` quoted for an error message, cut to ``limit`` characters."""
    return repr(raw) if len(raw) <= limit else repr(raw[:limit]) + f"... ({len(raw)} characters)"
