"""``python -m rover_kinoplan`` = the ``rover-kinoplan`` command."""

import sys

from rover_kinoplan.cli import main

sys.exit(main())
