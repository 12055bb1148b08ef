"""``python -m handgrasp``: the same command as ``handgrasp``."""

from .cli import main

raise SystemExit(main())
