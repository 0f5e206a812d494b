"""The link's measured round-trip time, and the retry timeout that follows it.

A smoothed round trip and its mean deviation as TCP keeps them (RFC 6298: gains 1/8
and 1/4, timeout = srtt + 4 × rttvar), sampled only from exchanges answered on their
first try (Karn's rule: an answer to a resent message cannot be timed). Until the
first sample the timeout is the mission protocol's default (1.5 s); a timeout never
drops below :data:`FLOOR` (a busy ground station is slow to read what arrived) nor
exceeds the protocol's 1.5 s, and doubles with each retry of the same exchange
:data:`DOUBLINGS` times at most: TCP backs off without bound because its losses mean
congestion, a radio's do not (at 20 % loss each way 36 % of exchanges fail; doubling up
to 1.5 s sent 5 requests in 3 s, so one in ~170 items went unanswered that long, one
transfer in ~4 had to start again after a SILENCE; 4 times the measured timeout sends 8).
"""

from __future__ import annotations

from dataclasses import dataclass

DEFAULT = 1.5  # s: the mission protocol's default timeout (mavlink.io, "Timeouts and Retries")
FLOOR = 0.1  # s: shortest retry timeout, whatever the loopback round trip
CEILING = 1.5  # s: longest retry timeout
DOUBLINGS = 2  # a resend waits at most 2**DOUBLINGS times the measured timeout


@dataclass
class RoundTrip:
    """Round-trip estimate (s) of one link; counts the exchanges it saw."""

    srtt: float | None = None
    rttvar: float = 0.0
    samples: int = 0
    resends: int = 0

    def sample(self, seconds: float) -> None:
        """One measured round trip (s) of an exchange answered on its first try."""
        self.samples += 1
        if self.srtt is None:
            self.srtt, self.rttvar = seconds, seconds / 2
            return
        self.rttvar = 0.75 * self.rttvar + 0.25 * abs(self.srtt - seconds)
        self.srtt = 0.875 * self.srtt + 0.125 * seconds

    def timeout(self, retry: int = 0) -> float:
        """Seconds to wait for an answer before resending, at the ``retry``-th resend."""
        base = DEFAULT if self.srtt is None else self.srtt + 4 * self.rttvar
        return min(CEILING, max(FLOOR, base) * 2 ** min(retry, DOUBLINGS))
