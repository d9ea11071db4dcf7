"""``python -m liggghts_flume.cli ARGS``: the same as ``flume ARGS`` (the tests call it so)."""

import sys

from . import main

sys.exit(main())
