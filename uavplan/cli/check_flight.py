"""``uavplan check-flight``: judge a flight log's track against a scenario's airspace."""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

import click
import numpy as np

from ..core.errors import UnsafeMissionError
from ..flight.glitches import MAX_SPEED
from ..flight.judge import AIRBORNE_HEIGHT, ALTITUDES, FlightReport, check_track
from ..flight.logs import SOURCES, read_flights
from ..mission.item import TERRAIN_FRAMES
from ..mission.safety import flown_route
from ..world.scenario import load_scenario
from ..world.track_margin import track_margin
from .common import (
    airspace_options,
    load_with_airspace,
    read_mission_with_home,
    report_errors,
    terrain_option,
)


@click.command("check-flight")
@click.argument("log", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("scenario", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--mission", "mission_file", type=click.Path(dir_okay=False, path_type=Path),
              help="The planned mission (.plan or .waypoints): report the track's largest"
                   " deviation from its route; its home altitude is --altitude relative's home.")
@click.option("--altitude", type=click.Choice(ALTITUDES), default="amsl", show_default=True,
              help="amsl: the log's AMSL altitude. relative: its altitude above home plus"
                   " the home altitude (the mission's home, else the scenario's origin.alt).")
@click.option("-q", "--quiet", is_flag=True, help="No report: only the exit code and errors.")
@airspace_options
@terrain_option
@report_errors
def check_flight_command(log, scenario, mission_file, altitude, quiet, airspace, at_time,
                         ignore_restriction, terrain):
    """Check the track flown in LOG (.tlog, .bin or .ulg) against SCENARIO.

    LOG is a MAVLink telemetry log, an ArduPilot DataFlash log or a PX4 ULog,
    told apart by content; junk and damaged packets are skipped and counted.
    Positions come from the fused estimate (GLOBAL_POSITION_INT, POS,
    vehicle_global_position), else the GPS's 3D fixes (GPS_RAW_INT, GPS,
    vehicle_gps_position, sensor_gps). A reboot splits the log into flights,
    each judged in turn; late packets are put in time order; glitches (jumps
    no vehicle flies) are reported, not judged. The airborne part of the track
    (from just before it first rises 0.5 m above the start until just after it
    last comes down) is judged as a polyline: minimum clearance to every NFZ
    with time and position, every NFZ entry, time outside the bounds; standing
    inside a zone is reported apart. Times are seconds since the autopilot
    booted (a tlog's header line also gives the UTC time its first sample was
    received).
    The zones are the scenario's, its zone files' and --airspace's (numbered
    after the scenario's own), filtered by --at and --ignore-restriction as
    plan and check filter them.

    With terrain (the scenario's terrain section, --terrain) the judged track's
    height above the ground is reported too (lowest and highest, when, where;
    the climb and the landing descent left out); below min_agl or above max_agl
    is unsafe.

    \b
    Exit codes: 0 the flight kept every clearance and stayed in the bounds,
    4 it entered an NFZ, came closer than the scenario's clearance, left the
    bounds, the height band or the log ends in the air (the worst of the log's flights),
    2 unreadable log, no usable position, bad scenario or mission file.

    \b
    Examples (the logs are the test suite's; nfz.tlog flies through five NFZ,
    clean.tlog through three zones of the ED-269 file):
      uavplan check-flight tests/flightlogs/clean.tlog missions/irchel-park.json
      uavplan check-flight tests/flightlogs/clean.ulg missions/irchel-park.json \\
          --mission missions/irchel-park.plan --altitude relative
      uavplan check-flight tests/flightlogs/nfz.tlog missions/irchel-park.json -q
      uavplan check-flight tests/flightlogs/clean.tlog missions/irchel-park.json \\
          --airspace missions/airspace/irchel-ed269.json --at 2026-07-01T10:00Z
    """
    flights = read_flights(log)
    judged = np.concatenate([np.column_stack([t.lat, t.lon]) for t in flights]) if flights \
        else None
    loaded_scenario = load_with_airspace(scenario, airspace, at_time, ignore_restriction,
                                         quiet, loader=load_scenario, around=judged,
                                         terrain=terrain)
    route = None
    home_alt = None
    notes: list[str] = []
    if mission_file is not None:
        mission = read_mission_with_home(mission_file)
        planned = flown_route(mission, loaded_scenario)
        route = planned.points
        home_alt = mission.home.alt if mission.home is not None else None
        if planned.return_seq is not None:
            notes.append(f"{mission_file}: the route ends at seq {planned.return_seq}"
                         " (return to launch): the flight home after it is not on the route")
        margin = track_margin(mission.firmware)
        # terrain-frame legs: the height trails the terrain target by the follow lag,
        # which the plan budgets by --speed; the track margin is the horizontal part
        follows = any(item.frame in TERRAIN_FRAMES for item in mission.items)
    if home_alt is None and loaded_scenario.terrain is not None:
        home_alt = loaded_scenario.terrain.start_ground  # home on the DEM ground
    problems: list[str] = []
    for track in flights:
        report = check_track(track, loaded_scenario, altitude, home_alt, route)
        agl = None
        if loaded_scenario.terrain is not None:
            from ..flight.terrain_check import track_agl

            agl = track_agl(report, loaded_scenario)
        mine = list(notes)
        if mission_file is not None and report.deviation is not None:
            strayed = report.deviation.horizontal if follows else report.deviation.distance
            if strayed > margin:
                mine.append(
                    f"the track strayed {strayed:.2f} m {'horizontally ' if follows else ''}"
                    f"from the mission's legs, more than the {margin:g} m track margin uavplan"
                    f" plans {mission.firmware} missions with: plan this vehicle's missions"
                    " with a larger --track-margin")
        found = report.problems() + (agl.problems if agl is not None else [])
        if len(flights) > 1:
            found = [f"flight {track.flight}: {line}" for line in found]
        if not quiet:
            for line in render(report, mission_file):
                click.echo(line)
            for line in agl.lines() if agl is not None else []:
                click.echo(line)
            for note in mine:
                click.echo(f"note: {note}")
            for line in found:
                click.echo(f"UNSAFE {line}")
        problems += found
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise UnsafeMissionError(f"flight log {log}: {problems[0]}{more}")


def render(report: FlightReport, mission_file: Path | None = None) -> list[str]:
    """The report's lines: summary, one per zone, bounds, deviation, notes."""
    track = report.track
    if report.altitude == "amsl":
        reference = "altitude AMSL"
    else:
        reference = f"altitude relative + home {report.home_alt:g} m AMSL"
    received = ""
    if track.received is not None and np.isfinite(track.received[0]):
        stamp = datetime.fromtimestamp(float(track.received[0]), UTC)
        received = f" (received from {stamp:%Y-%m-%d %H:%M:%S} UTC)"
    flight = f"flight {track.flight} of {track.flights}: " if track.flights > 1 else ""
    kind = "GPS" if track.message != SOURCES[track.format][0] else "fused position"
    lines = [f"{track.source}: {flight}{track.format}, {len(track)} {track.message} samples"
             f" ({kind}), t={track.time[0]:.1f}..{track.time[-1]:.1f} s{received};"
             f" {reference}"]
    for glitch in report.glitches:
        far = ("at an impossible position" if not np.isfinite(glitch.distance) else
               f"{glitch.distance:.0f} m away and back, faster than {MAX_SPEED:g} m/s")
        count = f"{glitch.samples} samples" if glitch.samples > 1 else "1 sample"
        lines.append(f"glitch at t={glitch.time:.1f} s: {count}, {glitch.quantity} {far},"
                     " not judged")
    for step in report.steps:
        lines.append(f"step at t={step.time:.1f} s: the position jumps {step.distance:.0f} m and"
                     " stays; the track is judged on each side, not across")
    for stay in report.ground:
        lines.append(f"on the ground inside {report.zone_label(stay.zone)}'s footprint"
                     f" t={stay.time_in:.1f}..{stay.time_out:.1f} s ({stay.samples} samples;"
                     " not flown, not an entry)")
    times = report.times
    if times is None:
        lines.append(f"not airborne: never more than {AIRBORNE_HEIGHT:g} m above the start")
    else:
        nearest = report.nearest
        clearance = ("no NFZ" if nearest is None else
                     f"min clearance {nearest.clearance:.3f} m"
                     f" ({report.zone_label(nearest.zone)} at t={nearest.time:.1f} s),"
                     f" {report.required:g} m required")
        lines.append(f"judged t={times[0]:.1f}..{times[1]:.1f} s, {report.length:.2f} m"
                     f" flown; {clearance}")
        for zone in report.zones:
            lines.append(f"{report.zone_label(zone.zone)}: min clearance {zone.clearance:.3f} m at"
                         f" t={zone.time:.1f} s, {_fmt(zone.position)}")
        if report.excursions:
            count = len(report.excursions)
            lines.append(f"bounds: outside for {report.time_outside:.1f} s in {count}"
                         f" stretch{'es' if count > 1 else ''}")
        else:
            lines.append("bounds: inside throughout")
        deviation = report.deviation
        if deviation is not None:
            lines.append(f"deviation from {mission_file}: max {deviation.horizontal:.2f} m"
                         f" horizontal (t={deviation.horizontal_time:.1f} s),"
                         f" {deviation.distance:.2f} m 3D (t={deviation.time:.1f} s)")
    lines += [f"note: {note}" for note in report.notes]
    return lines


def _fmt(p) -> str:
    return "[" + ", ".join(f"{x:.2f}" for x in p) + "]"
