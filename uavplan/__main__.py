"""``python -m uavplan`` runs the CLI."""

from .cli import main

main(prog_name="uavplan")
