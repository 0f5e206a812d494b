"""OpenAIP GeoJSON vertical limits -> local floor and ceiling (m).

OpenAIP's GeoJSON (its API and its OpenAir parser) gives a zone's limits as
``lowerCeiling`` and ``upperCeiling`` objects ``{value, unit, referenceDatum}``:
``unit`` ``FT``, ``M`` or ``FL`` (flight level), ``referenceDatum`` ``GND`` (above
ground: AGL), ``MSL`` (AMSL) or ``STD`` (standard pressure, with ``FL``). A flight level
is a pressure altitude: FL n lies near n x 100 ft AMSL, but the true altitude moves with
the day's pressure and temperature, so it is widened outward by :data:`FL_SPREAD_M` plus
:data:`FL_SPREAD_FRACTION` of it (QNH 950-1050 hPa, 30 degrees C from standard): a floor
that low, a ceiling that high. Other units, data or keys are refused.
"""

from __future__ import annotations

from typing import Any

FIELDS = ("lowerCeiling", "upperCeiling")
FOOT = 0.3048  # m
FL_SPREAD_M = 550.0  # m
FL_SPREAD_FRACTION = 0.12
DATUMS = {"GND": "AGL", "MSL": "AMSL"}


def recognised(props: dict) -> bool:
    """Whether a GeoJSON feature's properties hold OpenAIP's limits."""
    return any(key in props for key in FIELDS)


def limits(reader: Any, props: dict, where: str) -> Any:
    """The feature's :class:`uavplan.world.zonefiles.Limits`: floor and ceiling local z,
    m (missing: ground, unlimited), GND ones AGL."""
    out: list[tuple[float, bool] | None] = []
    for key, outward in (("lowerCeiling", -1.0), ("upperCeiling", 1.0)):
        value = props.get(key)
        at = f"{where}: {key}"
        if value is None:
            out.append(None)
            continue
        limit = reader.obj(value, at, required=("value", "unit", "referenceDatum"), allowed=())
        number = reader.numeric(limit["value"], f"{at}.value")
        unit, datum = limit["unit"], limit["referenceDatum"]
        if unit == "FL":
            if datum != "STD":
                reader.fail(f"{at}.referenceDatum", f"a flight level is on STD, not {datum!r}")
            feet = number * 100.0 * FOOT
            metres = feet + outward * (FL_SPREAD_M + FL_SPREAD_FRACTION * abs(feet))
            ref = "AMSL"
        elif unit in ("FT", "M"):
            if datum not in DATUMS:
                reader.fail(f"{at}.referenceDatum", f"unsupported datum {datum!r} (GND or MSL)")
            metres = number * (FOOT if unit == "FT" else 1.0)
            ref = DATUMS[datum]
        else:
            reader.fail(f"{at}.unit", f"unsupported unit {unit!r} (FT, M or FL)")
        out.append(reader.height(metres, ref, f"{at}.value", f"{at}.referenceDatum"))
    return reader.span(out[0], out[1], f"{where}: upperCeiling")
