"""``python -m cable_yaw.cli`` = ``cable-yaw``."""

import sys

from cable_yaw.cli import main

sys.exit(main())
