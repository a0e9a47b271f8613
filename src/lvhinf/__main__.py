"""``python -m lvhinf`` runs the command-line interface."""

import sys

from lvhinf.cli.main import main

sys.exit(main())
