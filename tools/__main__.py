"""``python -m kurv.tools`` runs the `kurv` command."""

import sys

from kurv.tools.cli import main

sys.exit(main())
