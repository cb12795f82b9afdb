"""``python -m spherical.cli``: the same as the ``spherical`` command."""

import sys

from . import main

sys.exit(main())
