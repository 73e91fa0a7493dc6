"""Moved to :mod:`socialzoo.utils.run_dirs`;
the old import works for one release, with a DeprecationWarning."""

import sys

from socialzoo.utils.moved import forward

__getattr__ = forward(__name__, "socialzoo.utils.run_dirs")

if __name__ == "__main__":  # python -m socialzoo.run_identity
    from socialzoo.experiments.run_dirs import main

    sys.exit(main())
