"""``python -m uvms_mission.bag {info,recover} BAG``: see :func:`uvms_mission.bag.cli.main`."""

import sys

from uvms_mission.bag.cli import main

sys.exit(main())
