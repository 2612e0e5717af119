"""`python -m paretolane.cli`: the `paretolane` command."""

import sys

from paretolane.cli import main

sys.exit(main())
