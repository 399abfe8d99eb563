"""``python -m pointparts`` runs the command line."""

from .cli import main

raise SystemExit(main())
