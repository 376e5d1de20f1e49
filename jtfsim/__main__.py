"""`python -m jtfsim` runs the command-line interface."""

import sys

from jtfsim.cli import main

sys.exit(main())
