"""Moved to :mod:`socialzoo.experiments.study`;
the old import works for one release, with a DeprecationWarning."""

import sys

from socialzoo.utils.moved import forward

__getattr__ = forward(__name__, "socialzoo.experiments.study")

if __name__ == "__main__":  # python -m socialzoo.study
    from socialzoo.experiments.study import main

    sys.exit(main())
