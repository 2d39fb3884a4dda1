"""``python -m bumpsim``: the command line (:func:`bumpsim.cli.main`; Ctrl-C while it starts:
``bumpsim/__init__.py``)."""
import sys

from .cli import main

sys.exit(main())
