"""``python -m asv_jsbsim`` = the ``asv-jsbsim`` command."""

import sys

from .cli import main

sys.exit(main())
