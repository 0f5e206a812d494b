"""Start-up: commands that never plan must not import scipy (issue 9, "Start-up").

Timing on a shared machine is noisy, so the tests pin the cause instead: which
heavy modules each command's import pulls in. Measured numbers are in the commit
message (``python -X importtime -c 'import uavplan.cli'``, ``time uavplan --version``).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import click
import pytest

from uavplan.cli import BLAS_THREADS, SUMMARIES, main

CASE10 = str(Path(__file__).resolve().parents[1] / "missions" / "paper" / "case10.json")
DEFAULT_PLAN_MODULES = {  # the default plan path, stage by stage (issue 16)
    "uavplan", "uavplan.cli", "uavplan.cli.common", "uavplan.cli.plan",
    "uavplan.core", "uavplan.core.errors", "uavplan.core.fileio", "uavplan.core.jsonfields",
    "uavplan.world", "uavplan.world.fields", "uavplan.world.geodesy", "uavplan.world.scenario",
    "uavplan.world.spheres", "uavplan.world.track_margin", "uavplan.world.zones",
    "uavplan.planning", "uavplan.planning.auto", "uavplan.planning.columns",
    "uavplan.planning.cruise", "uavplan.planning.exact",
    "uavplan.planning.flyable", "uavplan.planning.graph", "uavplan.planning.planner",
    "uavplan.planning.result", "uavplan.planning.taut",
    "uavplan.mission", "uavplan.mission.settings",
}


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
    assert "uavplan.planning.planner" not in modules and not SWARM & modules


def _imported_by_command(*args: str) -> set[str]:
    """Every module a whole ``uavplan ARGS`` process imported (it runs to its exit)."""
    return _imported_after(
        "import runpy, sys\n"
        f"sys.argv = ['uavplan', *{list(args)!r}]\n"
        "try:\n    runpy.run_module('uavplan', run_name='__main__')\n"
        "except SystemExit:\n    pass"
    )


SWARM = {"uavplan.planning.swarm", "uavplan.planning.spline", "uavplan.planning.pso",
         "scipy.interpolate"}


DEFAULT_PLAN_LIBRARIES = {"click", "numpy", "rustworkx"}  # third-party, top level


def test_default_plan_imports_only_the_default_pipeline():
    """Issue 16: the default plan of case 10 (a path, no mission) imports the world, the
    exact pipeline, numpy and rustworkx, but no scipy at all (its graphs, 4,927 edges,
    are searched by rustworkx: scipy.sparse.csgraph costs ~0.3 s to import), no shapely
    (its 40 zones are sorted by boxes, :data:`uavplan.planning.taut.HULL_ZONES`), no
    swarm, no pymap3d (no geodetic output), no pymavlink, no uploader and no matplotlib."""
    modules = _imported_by_command("plan", CASE10, "-q")
    assert "uavplan.planning.auto" in modules and "scipy" not in modules
    assert not (SWARM | {"scipy.optimize", "pymap3d", "pymavlink", "uavplan.link.upload",
                         "numpy.ma", "tempfile",
                         "uavplan.mission.item", "uavplan.view.plot", "matplotlib",
                         "mavsdk"}) & modules
    uavplan_modules = {m for m in modules if m.startswith("uavplan")}
    assert uavplan_modules == DEFAULT_PLAN_MODULES
    not_libraries = set(sys.stdlib_module_names) | {"uavplan", "cython_runtime"}  # Cython's
    libraries = {m.split(".")[0] for m in modules} - not_libraries
    assert {m for m in libraries if not m.startswith("_")} == DEFAULT_PLAN_LIBRARIES


def test_a_swarm_plan_imports_the_swarm_and_a_mission_the_mission_stage(tmp_path):
    """The lazy imports are the ones that run: -a npso brings the swarm, -o .plan the
    mission formats and pymavlink (and no uploader without --upload)."""
    modules = _imported_by_command("plan", CASE10, "-q", "-a", "npso", "--iterations", "2")
    assert modules >= SWARM
    modules = _imported_by_command("plan", CASE10, "-q", "-o", str(tmp_path / "m.plan"))
    assert (tmp_path / "m.plan").exists()
    assert {"uavplan.mission.export", "uavplan.mission.formats.qgc_plan", "pymavlink"} <= modules
    assert not (SWARM | {"uavplan.link.upload"}) & modules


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


@pytest.mark.parametrize(("given", "kept"), [(None, "1"), ("3", "3")])
def test_a_command_runs_numpy_blas_on_one_thread_unless_told(given, kept):
    """A uavplan process sets the BLAS thread counts before numpy loads (a thread pool
    beside its small matrices cost a plan seconds of CPU); a user's own value stays."""
    probe = ("import os, sys\n"
             "from uavplan.cli import main\n"
             "try:\n    main(['--version'])\nexcept SystemExit:\n    pass\n"
             "print(' '.join(os.environ.get(n, '-') for n in"
             " ('OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS', 'OMP_NUM_THREADS')))")
    env = {k: v for k, v in os.environ.items() if k not in BLAS_THREADS}
    if given is not None:
        env["OPENBLAS_NUM_THREADS"] = given
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, timeout=60, env=env).stdout.split()
    assert out[-3:] == [kept, "1", "1"]  # after the --version line
