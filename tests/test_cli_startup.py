"""Start-up: commands that never plan must not import scipy (issue 9, "Start-up").

Timing on a shared machine is noisy, so the tests pin the cause instead: which
heavy modules each command's import pulls in. Measured numbers are in the commit
message (``python -X importtime -c 'import uavplan.cli'``, ``time uavplan --version``).
"""

from __future__ import annotations

import subprocess
import sys

import click
import pytest

from uavplan.cli import SUMMARIES, main


def _imported_after(code: str) -> set[str]:
    probe = f"{code}\nimport sys\nprint(' '.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, timeout=60).stdout
    return set(out.split())


def test_cli_entry_imports_no_numpy_scipy_or_pymavlink():
    modules = _imported_after("import uavplan.cli")
    assert not {"scipy", "numpy", "pymavlink"} & modules


@pytest.mark.parametrize("command", ["check", "upload", "download", "bench"])
def test_commands_that_do_not_plan_do_not_import_scipy(command):
    modules = _imported_after(f"import uavplan, uavplan.cli.{command}")
    assert "scipy" not in modules
    assert "uavplan.planning.planner" not in modules


def test_plan_command_module_defers_the_planner_to_the_run():
    modules = _imported_after("import uavplan.cli.plan")
    assert "scipy" not in modules


def test_lazy_package_attributes_still_work():
    modules = _imported_after("from uavplan import load_scenario")
    assert "scipy" not in modules
    import uavplan

    assert callable(uavplan.plan) and callable(uavplan.parse_scenario)
    with pytest.raises(AttributeError):
        uavplan.no_such_name  # noqa: B018


def test_help_lists_every_command_and_every_listed_command_resolves():
    ctx = click.Context(main)
    assert list(SUMMARIES) == main.list_commands(ctx)
    for name in SUMMARIES:
        command = main.get_command(ctx, name)
        assert command is not None and command.name == name
    assert main.get_command(ctx, "nope") is None


def test_version_runs_as_a_process():
    done = subprocess.run([sys.executable, "-m", "uavplan", "--version"], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0 and "version" in done.stdout
