"""``uavplan`` command line: one thin module per subcommand."""

from __future__ import annotations

import click

from .bench import bench_command
from .check import check_command
from .download import download_command
from .plan import plan_command
from .upload import upload_command


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="uavplan")
def main() -> None:
    """Plan obstacle-free drone paths and turn them into autopilot missions.

    \b
    Examples:
      uavplan plan missions/zurich-hoengg.json -o hoengg.plan
      uavplan plan scene.json -a cpso --particles 200 --iterations 150 -o path.json
    """


main.add_command(plan_command)
main.add_command(check_command)
main.add_command(bench_command)
main.add_command(upload_command)
main.add_command(download_command)
