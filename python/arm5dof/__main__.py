"""``python -m arm5dof``: the same as the ``arm5dof`` command."""

import sys

from arm5dof.cli import main

sys.exit(main())
