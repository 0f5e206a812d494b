"""Every example in every ``--help`` parses and names files that exist or that an
earlier example writes (issue 9: stale examples named missions that do not exist)."""

from __future__ import annotations

import shlex
from pathlib import Path

import click

from uavplan.cli import main

ROOT = Path(__file__).resolve().parent.parent
INPUT_SUFFIXES = (".json", ".plan", ".waypoints")


def _examples() -> list[tuple[str, list[str]]]:
    ctx = click.Context(main, info_name="uavplan")
    found = []
    commands = [("", main)] + [(n, main.get_command(ctx, n)) for n in main.list_commands(ctx)]
    for name, command in commands:
        text = (command.help or "").replace("\\\n", " ")  # join continued lines
        for line in text.splitlines():
            if line.strip().startswith("uavplan "):
                found.append((name, shlex.split(line.strip())[1:]))
    return found


def test_every_command_has_examples():
    named = {name for name, _ in _examples()}
    assert named >= {"", "plan", "check", "bench", "upload", "download"}


def test_every_example_parses_with_its_command():
    for _, argv in _examples():
        ctx = main.make_context("uavplan", list(argv), resilient_parsing=False)
        sub = main.get_command(ctx, argv[0])
        assert sub is not None, argv
        # make_context runs click's parsing and type conversion, not the command
        sub.make_context(argv[0], list(argv[1:]), parent=ctx)


def test_every_example_input_exists_or_is_written_by_an_example():
    written: set[str] = set()
    for _, argv in _examples():
        for flag in ("-o", "--output", "--plot"):
            if flag in argv:
                written.add(argv[argv.index(flag) + 1])
    for _, argv in _examples():
        outputs = {argv[i + 1] for i, a in enumerate(argv[:-1]) if a in ("-o", "--output",
                                                                         "--plot", "--out")}
        for arg in argv[1:]:
            if arg.startswith("-") or arg in outputs or not arg.endswith(INPUT_SUFFIXES):
                continue
            assert (ROOT / arg).is_file() or arg in written, f"{argv}: {arg} does not exist"
