"""``python -m arm5dof``: the same as the ``arm5dof`` command."""

import sys

from arm5dof.cli import main

if __name__ == "__main__":
    sys.exit(main())
