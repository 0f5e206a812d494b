"""When a zone-file zone is active: ED-269 ``applicability`` (date-time windows, daily
schedules) and ``--at`` times.

An ED-269 zone's ``applicability`` is a list of ``TimePeriod`` entries; the zone is
active at a time when any entry covers it. An entry covers a time when

* its dates hold it: ``permanent: "YES"`` (always), else ``startDateTime`` ..
  ``endDateTime`` (ISO 8601 date-times; a missing one is open; bounds included), and
* its ``schedule`` (a list of ``DailyPeriod``; absent = every day, all day) holds it:
  any period whose ``day`` list (``MON`` .. ``SUN``, or ``ANY``) names the day the
  period starts on, between its ``startTime`` and ``endTime``.

ED-269's ``TimeType`` is ``hh:mm`` followed by the time zone (``23:20Z``; its
examples write ``00:00:00.00Z``), so each time carries its own offset: ``Z`` or
``+hh:mm``/``+hhmm``; a time without one is UTC, as ``--at`` and the date-times
here. The day is the day in the ``startTime``'s offset. An ``endTime`` at or before the
``startTime`` (clock time, in the start's offset) ends on the next day: ``22:00Z`` ..
``06:00Z`` on ``FRI`` runs Friday 22:00 to Saturday 06:00, and ``00:00Z`` .. ``00:00Z``
is the whole day (AIXM's H24, from which ED-269's schedule comes). ``endTime`` may be
``24:00`` (the end of the day). ED-318's sunrise/sunset events (``startEvent``,
``endEvent``) are not supported. ED-318's ``limitedApplicability`` is read the same way;
the Swiss CIS sample names the schedule ``dailyPeriod``, and a daily period with no day
and no times (its only one) restricts nothing. A key outside these in an entry or a
daily period is refused: it may change when the zone is active. Any fault is
:class:`~uavplan.core.errors.ScenarioError` naming the file, the zone and the field.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta, timezone
from typing import Any

from ..core.errors import ScenarioError
from ..core.jsonfields import FieldReader, kind, shown

DAYS = ("MON", "TUE", "WED", "THU", "FRI", "SAT", "SUN")  # datetime.weekday() order
DAY = 86_400  # s
PERIOD_FIELDS = ("permanent", "startDateTime", "endDateTime", "schedule", "dailyPeriod")
DAILY_FIELDS = ("day", "startTime", "endTime", "startEvent", "endEvent")
_TIME = re.compile(r"(\d{2}):(\d{2})(?::(\d{2})(\.\d+)?)?(Z|[+-]\d{2}:?\d{2})?", re.I)


def parse_time(text: str, where: str = "--at") -> datetime:
    """ISO 8601 date-time (``Z`` or an offset; none means UTC) as an aware datetime."""
    try:
        value = datetime.fromisoformat(text.strip().replace("Z", "+00:00").replace("z", "+00:00"))
    except ValueError:
        raise ScenarioError(f"{where}: {shown(text)!r} is not an ISO 8601 date and time"
                            " (e.g. 2026-07-01T10:00Z)") from None
    return value if value.tzinfo else value.replace(tzinfo=UTC)


@dataclass(frozen=True)
class DailyPeriod:
    """A weekly repeating window: ``days`` (0 = Monday) it starts on, ``start`` s after
    midnight at UTC offset ``offset`` s, lasting ``length`` s (0 < length <= 1 day)."""

    days: frozenset[int]
    start: float
    offset: float
    length: float

    def covers(self, at: datetime) -> bool:
        """Whether ``at`` (aware) is in the window that starts on its day or the day before."""
        local = at.astimezone(timezone(timedelta(seconds=self.offset)))
        clock = local.hour * 3600 + local.minute * 60 + local.second + local.microsecond / 1e6
        return any((local.weekday() - back) % 7 in self.days
                   and 0.0 <= clock + back * DAY - self.start <= self.length
                   for back in (0, 1))


@dataclass(frozen=True)
class Period:
    """One ``applicability`` entry: dates (None: open) and daily ``schedule`` (None: all day)."""

    start: datetime | None
    end: datetime | None
    schedule: tuple[DailyPeriod, ...] | None = None

    def covers(self, at: datetime) -> bool:
        """Whether the entry makes its zone active at ``at`` (aware)."""
        if (self.start is not None and at < self.start) or (self.end is not None
                                                            and at > self.end):
            return False
        return self.schedule is None or any(p.covers(at) for p in self.schedule)


def read_applicability(reader: FieldReader, value: Any, where: str,
                       key: str = "applicability") -> list[Period] | None:
    """A zone's ``applicability`` (an entry or a list of them; ED-318's
    ``limitedApplicability``, named by ``key``) as periods; None (always active) when it
    is missing or empty. ``where`` names the zone in messages."""
    if value is None:
        return None
    if isinstance(value, dict):
        value = [value]
    if not isinstance(value, list):
        reader.fail(f"{where}: {key}", f"expected a list, got {kind(value)}")
    periods = []
    for k, entry in enumerate(value):
        at = f"{where}: {key}[{k}]"
        entry = reader.obj(entry, at, allowed=PERIOD_FIELDS)
        if "schedule" in entry and "dailyPeriod" in entry:
            reader.fail(f"{at}.dailyPeriod", "both schedule and dailyPeriod: give one")
        name = "schedule" if "schedule" in entry else "dailyPeriod"
        schedule = None
        if entry.get(name) is not None:
            schedule = _schedule(reader, entry[name], f"{at}.{name}")
        if str(entry.get("permanent", "")).upper() == "YES":
            periods.append(Period(None, None, schedule))
            continue
        bounds = []
        for key in ("startDateTime", "endDateTime"):
            text = entry.get(key)
            if text is not None and not isinstance(text, str):
                reader.fail(f"{at}.{key}", f"expected a string, got {kind(text)}")
            bounds.append(None if text is None else parse_time(text, f"{reader.source}:"
                                                                     f" {at}.{key}"))
        periods.append(Period(bounds[0], bounds[1], schedule))
    return periods or None


def _schedule(reader: FieldReader, value: Any, where: str) -> tuple[DailyPeriod, ...] | None:
    """Daily periods; None (all day) when every period is blank (no day, no times: the
    Swiss CIS sample's ``dailyPeriod``)."""
    if not isinstance(value, list) or not value:
        got = "an empty list" if value == [] else kind(value)
        reader.fail(where, f"expected a list of daily periods (day, startTime, endTime),"
                    f" got {got}")
    periods = [(reader.obj(p, f"{where}[{j}]", allowed=DAILY_FIELDS), f"{where}[{j}]")
               for j, p in enumerate(value)]
    if all(p.get("day") in (None, []) and all(p.get(k) is None for k in DAILY_FIELDS[1:])
           for p, _ in periods):
        return None
    return tuple(_daily(reader, p, at) for p, at in periods)


def _daily(reader: FieldReader, period: dict, where: str) -> DailyPeriod:
    for event in ("startEvent", "endEvent"):
        if period.get(event) is not None:
            reader.fail(f"{where}.{event}", "sunrise/sunset events are not supported"
                        " (give startTime and endTime)")
    days = reader.key(period, "day", where)
    if not isinstance(days, list) or not 1 <= len(days) <= 7:
        got = f"{len(days)} items" if isinstance(days, list) else kind(days)
        reader.fail(f"{where}.day", f"expected a list of 1 to 7 days (MON..SUN or ANY),"
                    f" got {got}")
    numbers: set[int] = set()
    for i, day in enumerate(days):
        code = day.upper() if isinstance(day, str) else None
        if code == "ANY":
            numbers.update(range(7))
        elif code in DAYS:
            numbers.add(DAYS.index(code))
        else:
            reader.fail(f"{where}.day[{i}]", f"unknown day {shown(str(day))!r}"
                        " (MON, TUE, WED, THU, FRI, SAT, SUN or ANY)")
    start, start_offset = _clock(reader, reader.key(period, "startTime", where),
                                 f"{where}.startTime", end=False)
    end, end_offset = _clock(reader, reader.key(period, "endTime", where),
                             f"{where}.endTime", end=True)
    length = (end - start + start_offset - end_offset) % DAY or DAY
    return DailyPeriod(frozenset(numbers), start, start_offset, length)


def _clock(reader: FieldReader, value: Any, where: str, end: bool) -> tuple[float, float]:
    """An ED-269 time as (s after midnight, UTC offset s); ``24:00`` only as an end."""
    match = _TIME.fullmatch(value.strip()) if isinstance(value, str) else None
    hint = "(hh:mm[:ss] and a time zone, e.g. 08:00Z or 08:00+01:00)"
    if match is None:
        reader.fail(where, f"{shown(str(value))!r} is not a time {hint}" if isinstance(
            value, str) else f"expected a time string {hint}, got {kind(value)}")
    hours, minutes = int(match[1]), int(match[2])
    seconds = int(match[3] or 0) + float(match[4] or 0.0)
    midnight = end and hours == 24 and minutes == 0 and seconds == 0
    if not (hours < 24 or midnight) or minutes > 59 or seconds >= 60:
        reader.fail(where, f"{shown(value)!r} is not a time of day {hint}")
    offset = 0.0
    zone = (match[5] or "Z").upper()
    if zone != "Z":
        digits = zone[1:].replace(":", "")
        off_h, off_m = int(digits[:2]), int(digits[2:])
        if off_h > 23 or off_m > 59:
            reader.fail(where, f"{shown(value)!r}: time zone {zone} is not an offset {hint}")
        offset = (1 if zone[0] == "+" else -1) * (off_h * 3600 + off_m * 60)
    return hours * 3600 + minutes * 60 + seconds, offset
