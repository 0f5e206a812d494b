"""Typed access to decoded JSON whose faults name the source file and the field.

Shared by the scenario loader and the ``.plan`` reader: every fault raises the
reader's error class with a one-line ``"{source}: {field}: {fault}"`` message.
"""

from __future__ import annotations

import json
import math
from typing import Any, NoReturn

from .errors import InputError


class FieldReader:
    """Checks JSON values; ``where`` is the dotted field path used in messages."""

    def __init__(self, source: str, error: type[InputError] = InputError):
        self.source = source
        self.error = error

    def decode(self, text: str) -> Any:
        """JSON ``text`` decoded; a syntax fault names the line and column."""
        try:
            return json.loads(text)
        except json.JSONDecodeError as err:
            self.fail("", f"not valid JSON: {err.msg} (line {err.lineno}, column {err.colno})")

    def fail(self, where: str, message: str) -> NoReturn:
        prefix = f"{self.source}: {where}: " if where else f"{self.source}: "
        raise self.error(prefix + message)

    def obj(self, value: Any, where: str, required: tuple[str, ...] = ()) -> dict:
        """``value`` as an object holding every key in ``required``."""
        if not isinstance(value, dict):
            self.fail(where, f"expected an object, got {kind(value)}")
        for key in required:
            self.key(value, key, where)
        return value

    def key(self, data: dict, key: str, where: str) -> Any:
        """``data[key]``, or a "missing required key" fault."""
        if key not in data:
            self.fail(f"{where}.{key}" if where else key, "missing required key")
        return data[key]

    def number(self, value: Any, where: str, nullable: bool = False,
               finite: bool = False) -> float:
        """A JSON number as float; ``null`` is NaN when ``nullable``."""
        if value is None and nullable:
            return math.nan
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(where, f"expected a number, got {kind(value)}")
        if finite and not math.isfinite(value):
            self.fail(where, f"expected a finite number, got {value}")
        return float(value)

    def integer(self, value: Any, where: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(where, f"expected an integer, got {kind(value)}")
        return value

    def numbers(self, value: Any, where: str, count: int, nullable: bool = False,
                finite: bool = False) -> list[float]:
        """A list of exactly ``count`` numbers."""
        if not isinstance(value, list) or len(value) != count:
            got = f"a list of {len(value)}" if isinstance(value, list) else kind(value)
            self.fail(where, f"expected a list of {count} numbers, got {got}")
        return [self.number(v, f"{where}[{i}]", nullable, finite) for i, v in enumerate(value)]


def kind(value: Any) -> str:
    """How a JSON value reads in an error message: "an object", "null", "int 3"."""
    names = {dict: "an object", list: "a list", str: "a string", bool: "a boolean"}
    if value is None:
        return "null"
    return names.get(type(value), f"{type(value).__name__} {value!r}")
