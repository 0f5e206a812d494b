"""ED-269 ``applicability`` schedules for ``--at`` (issue 11 leftovers).

ED-269's ``TimePeriod`` holds ``permanent``, ``startDateTime``, ``endDateTime`` and a
``schedule`` of ``DailyPeriod`` {``day``: 1-7 of MON..SUN or ANY, ``startTime``,
``endTime``: ``hh:mm`` and a time zone, e.g. ``23:20Z``}. The calendar of 2026:
1 July is a Wednesday.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from conftest import scene

from uavplan.cli import main
from uavplan.core.errors import ScenarioError
from uavplan.world.scenario import Origin
from uavplan.world.zonefiles import parse_time, read_airspace, select

ROOT = Path(__file__).resolve().parents[1]
ORIGIN = Origin(47.397742, 8.545594, 488.0)
CIRCLE = {"uomDimensions": "M", "horizontalProjection": {
    "type": "Circle", "center": [8.5460, 47.3980], "radius": 5}}


def zone_file(tmp_path: Path, applicability, name: str = "zones.json") -> Path:
    """An ED-269 file of one circle, ``T-1``, with this ``applicability``."""
    path = tmp_path / name
    zone = {"identifier": "T-1", "country": "CHE", "restriction": "PROHIBITED",
            "geometry": [copy.deepcopy(CIRCLE)]}
    if applicability is not None:
        zone["applicability"] = applicability
    path.write_text(json.dumps({"features": [zone]}))
    return path


def daily(day, start, end) -> list[dict]:
    return [{"permanent": "YES", "schedule": [{"day": day, "startTime": start,
                                               "endTime": end}]}]


def active(tmp_path: Path, applicability, at: str | None) -> bool:
    zones = read_airspace(zone_file(tmp_path, applicability), ORIGIN)
    return bool(select(zones, None if at is None else parse_time(at)))


@pytest.mark.parametrize(("at", "expected"), [
    ("2026-07-01T10:00Z", True),   # Wednesday, inside the window
    ("2026-07-01T08:00Z", True),   # the ends count, as startDateTime..endDateTime's do
    ("2026-07-01T18:00Z", True),
    ("2026-07-01T07:59:59Z", False),  # outside the time
    ("2026-07-01T18:00:01Z", False),
    ("2026-07-02T10:00Z", False),  # Thursday: outside the day
    ("2026-07-04T10:00Z", True),   # Saturday
    ("2026-07-01T19:30+02:00", True),  # --at's offset counts: 17:30 UTC
    ("2026-07-01T21:00+02:00", False),  # 19:00 UTC
    (None, True),                  # without --at every zone counts
])
def test_a_daily_window_on_listed_days(tmp_path, at, expected):
    assert active(tmp_path, daily(["WED", "SAT"], "08:00Z", "18:00Z"), at) is expected


@pytest.mark.parametrize(("at", "expected"), [
    ("2026-07-03T23:00Z", True),   # Friday night
    ("2026-07-04T03:00Z", True),   # Saturday early: Friday's window goes on
    ("2026-07-04T06:00Z", True),
    ("2026-07-04T06:01Z", False),
    ("2026-07-04T23:00Z", False),  # Saturday night: Saturday is not listed
    ("2026-07-03T03:00Z", False),  # Friday early: Thursday is not listed
    ("2026-07-03T21:59Z", False),
])
def test_an_end_before_the_start_runs_past_midnight(tmp_path, at, expected):
    assert active(tmp_path, daily(["FRI"], "22:00Z", "06:00Z"), at) is expected


@pytest.mark.parametrize(("window", "at", "expected"), [
    (("00:00Z", "00:00Z"), "2026-07-02T13:00Z", True),   # equal ends: the whole day (H24)
    (("00:00Z", "00:00Z"), "2026-07-03T00:00Z", True),   # ... to the next midnight
    (("00:00Z", "00:00Z"), "2026-07-03T00:00:01Z", False),
    (("08:00Z", "24:00Z"), "2026-07-02T23:59Z", True),   # 24:00: the end of the day
    (("08:00Z", "24:00Z"), "2026-07-03T00:01Z", False),
    (("08:00:30.5Z", "09:00:00.00Z"), "2026-07-02T08:00:30Z", False),  # seconds count
    (("08:00:30.5Z", "09:00:00.00Z"), "2026-07-02T08:00:31Z", True),
    (("08:00", "09:00"), "2026-07-02T08:30Z", True),     # no time zone: UTC
])
def test_whole_days_24_00_seconds_and_utc_default(tmp_path, window, at, expected):
    assert active(tmp_path, daily(["THU"], *window), at) is expected


@pytest.mark.parametrize(("window", "at", "expected"), [
    # each time has its own offset; the day is the day at the startTime's offset
    (("08:00+02:00", "18:00+02:00"), "2026-07-01T06:30Z", True),
    (("08:00+02:00", "18:00+02:00"), "2026-07-01T16:30Z", False),
    (("08:00+0200", "16:00Z"), "2026-07-01T15:59Z", True),   # +hhmm, and mixed offsets
    (("00:30+02:00", "02:00+02:00"), "2026-06-30T22:45Z", True),  # Tue UTC, Wed at +02:00
    (("00:30+02:00", "02:00+02:00"), "2026-07-01T22:45Z", False),  # Wed UTC, Thu at +02:00
    (("20:00-05:00", "23:00-05:00"), "2026-07-02T01:30Z", True),   # Thu UTC, Wed at -05:00
])
def test_time_zones_of_the_times(tmp_path, window, at, expected):
    assert active(tmp_path, daily(["WED"], *window), at) is expected


def test_any_day_and_several_periods(tmp_path):
    every_day = daily(["ANY"], "09:00Z", "10:00Z")
    assert all(active(tmp_path, every_day, f"2026-07-{d:02d}T09:30Z") for d in range(1, 8))
    assert not active(tmp_path, every_day, "2026-07-01T10:30Z")
    two = [{"permanent": "YES", "schedule": [
        {"day": ["MON"], "startTime": "09:00Z", "endTime": "10:00Z"},
        {"day": ["TUE", "sun"], "startTime": "14:00Z", "endTime": "15:00Z"}]}]
    assert active(tmp_path, two, "2026-07-06T09:30Z")       # Monday, first period
    assert active(tmp_path, two, "2026-07-05T14:30Z")       # Sunday (lower case is read)
    assert not active(tmp_path, two, "2026-07-06T14:30Z")   # Monday afternoon


def test_the_schedule_holds_only_within_the_dates(tmp_path):
    july = [{"permanent": "NO", "startDateTime": "2026-07-01T00:00:00Z",
             "endDateTime": "2026-07-31T23:59:59Z",
             "schedule": [{"day": ["WED"], "startTime": "08:00Z", "endTime": "18:00Z"}]}]
    assert active(tmp_path, july, "2026-07-08T10:00Z")
    assert not active(tmp_path, july, "2026-08-05T10:00Z")   # a Wednesday in August
    assert not active(tmp_path, july, "2026-06-24T10:00Z")   # and in June
    # several entries: any one covering the time makes the zone active
    other = july + [{"permanent": "NO", "startDateTime": "2026-08-05T09:00:00Z",
                     "endDateTime": "2026-08-05T09:30:00Z"}]
    assert active(tmp_path, other, "2026-08-05T09:15Z")


def test_the_example_zone_file_schedules_its_concerts():
    """The bundled CHE-IRC-003: July 2026, Wednesdays and Saturdays 08:00-18:00 UTC."""
    path = ROOT / "missions" / "airspace" / "irchel-ed269.json"
    zones = read_airspace(path, ORIGIN)
    concert = [z for z in zones if z.identifier == "CHE-IRC-003"]
    assert len(concert) == 1 and concert[0].windows[0].schedule is not None
    on = {at: bool(select(concert, parse_time(at))) for at in (
        "2026-07-01T10:00Z", "2026-07-04T17:59Z", "2026-07-02T10:00Z", "2026-07-01T19:00Z",
        "2026-08-01T10:00Z")}
    assert list(on.values()) == [True, True, False, False, False]


@pytest.mark.parametrize(("applicability", "fragment"), [
    ([{"permanent": "YES", "schedule": {"day": ["MON"]}}],
     "applicability[0].schedule: expected a list of daily periods"),
    ([{"permanent": "YES", "schedule": []}],
     "applicability[0].schedule: expected a list of daily periods (day, startTime, endTime),"
     " got an empty list"),
    ([{"permanent": "YES", "schedule": ["MON 08-18"]}],
     "applicability[0].schedule[0]: expected an object, got a string"),
    (daily("MON", "08:00Z", "18:00Z"),
     "applicability[0].schedule[0].day: expected a list of 1 to 7 days"),
    (daily([], "08:00Z", "18:00Z"), "schedule[0].day: expected a list of 1 to 7 days"),
    (daily(["MON"] * 8, "08:00Z", "18:00Z"), "schedule[0].day: expected a list of 1 to 7"),
    (daily(["MON", "Monday"], "08:00Z", "18:00Z"),
     "applicability[0].schedule[0].day[1]: unknown day 'Monday'"),
    (daily([1], "08:00Z", "18:00Z"), "schedule[0].day[0]: unknown day '1'"),
    ([{"permanent": "YES", "schedule": [{"day": ["MON"], "endTime": "18:00Z"}]}],
     "applicability[0].schedule[0].startTime: missing required key"),
    ([{"permanent": "YES", "schedule": [{"day": ["MON"], "startTime": "18:00Z"}]}],
     "applicability[0].schedule[0].endTime: missing required key"),
    (daily(["MON"], "8:00Z", "18:00Z"),
     "applicability[0].schedule[0].startTime: '8:00Z' is not a time"),
    (daily(["MON"], "08:00Z", "25:00Z"),
     "applicability[0].schedule[0].endTime: '25:00Z' is not a time of day"),
    (daily(["MON"], "08:60Z", "18:00Z"), "schedule[0].startTime: '08:60Z' is not a time of"),
    (daily(["MON"], "24:00Z", "18:00Z"), "schedule[0].startTime: '24:00Z' is not a time of"),
    (daily(["MON"], "08:00Z", "24:30Z"), "schedule[0].endTime: '24:30Z' is not a time of"),
    (daily(["MON"], "08:00Z", "2026-07-01T18:00Z"), "schedule[0].endTime: '2026-07-01T18"),
    (daily(["MON"], "08:00+25:00", "18:00Z"),
     "schedule[0].startTime: '08:00+25:00': time zone +25:00 is not an offset"),
    (daily(["MON"], 800, "18:00Z"),
     "schedule[0].startTime: expected a time string (hh:mm[:ss] and a time zone, e.g. 08:00Z"
     " or 08:00+01:00), got int 800"),
    ([{"permanent": "YES", "schedule": [{"day": ["MON"], "startEvent": "SR",
                                         "endTime": "18:00Z"}]}],
     "schedule[0].startEvent: sunrise/sunset events are not supported"),
    ([{"permanent": "NO", "startDateTime": "2026-07-01T00:00Z",
       "schedule": [{"day": ["XYZ"], "startTime": "08:00Z", "endTime": "18:00Z"}]}],
     "applicability[0].schedule[0].day[0]: unknown day 'XYZ'"),
])
def test_malformed_schedules_exit_2_naming_file_zone_and_field(tmp_path, applicability,
                                                               fragment):
    zones = zone_file(tmp_path, applicability)
    with pytest.raises(ScenarioError) as caught:
        read_airspace(zones, ORIGIN)
    assert str(caught.value).startswith(f"{zones}: zone T-1: ")
    assert fragment in str(caught.value), str(caught.value)
    scenario = tmp_path / "s.json"
    scenario.write_text(json.dumps(scene()))
    for options in ([], ["--at", "2026-07-01T10:00Z"]):  # read, and refused, either way
        result = CliRunner().invoke(main, ["check", str(ROOT / "tests/golden/straight-line"
                                                                ".waypoints"),
                                           str(scenario), "--airspace", str(zones), *options])
        assert result.exit_code == 2, result.output
        (line,) = result.stderr.splitlines()
        assert line == f"uavplan: error: {caught.value}"


def test_a_geojson_zone_reads_the_same_schedule(tmp_path):
    path = tmp_path / "op.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [{
        "type": "Feature", "geometry": {"type": "Point", "coordinates": [8.546, 47.398]},
        "properties": {"identifier": "OP-1", "radius": 5,
                       "applicability": daily(["WED"], "08:00Z", "18:00Z")}}]}))
    zones = read_airspace(path, ORIGIN)
    assert select(zones, parse_time("2026-07-01T10:00Z"))
    assert not select(zones, parse_time("2026-07-02T10:00Z"))
    bad = json.loads(path.read_text())
    bad["features"][0]["properties"]["applicability"][0]["schedule"][0]["day"] = ["W"]
    path.write_text(json.dumps(bad))
    with pytest.raises(ScenarioError, match=r"op.geojson: zone OP-1: applicability\[0\]"
                                            r"\.schedule\[0\]\.day\[0\]: unknown day 'W'"):
        read_airspace(path, ORIGIN)
