"""python -m socialzoo.experiments.study (also python -m socialzoo.study)."""

import sys

from socialzoo.experiments.study.cli import main

sys.exit(main())
