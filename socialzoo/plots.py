"""Moved to :mod:`socialzoo.experiments.plots`;
the old import works for one release, with a DeprecationWarning."""

import sys

from socialzoo.utils.moved import forward

__getattr__ = forward(__name__, "socialzoo.experiments.plots")

if __name__ == "__main__":  # python -m socialzoo.plots
    from socialzoo.experiments.plots import main

    sys.exit(main())
