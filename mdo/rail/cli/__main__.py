"""``python -m railmdo.mdo.rail.cli``: the same as the ``railmdo`` console script."""

import sys

from railmdo.mdo.rail.cli import main

sys.exit(main())
