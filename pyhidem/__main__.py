"""``python -m pyhidem``: the ``pyhidem`` command (:func:`pyhidem.cli.main`)."""

import sys

from .cli import main

sys.exit(main())
