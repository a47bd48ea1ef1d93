"""``python -m hexapod_pin.studies``: the paper's studies and the ladder (the command is ``studies.command``)."""

import sys

from .command import main

if __name__ == "__main__":
    sys.exit(main())
