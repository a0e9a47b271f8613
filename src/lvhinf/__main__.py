"""``python -m lvhinf`` runs the command-line interface."""

from lvhinf.cli.main import console

console()
