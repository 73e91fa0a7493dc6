"""``python -m socialzoo.realism``: see :mod:`socialzoo.realism.cli`."""

import sys

from socialzoo.realism.cli import main

sys.exit(main())
