"""``python -m gridshell``: the command line interface."""

from gridshell.cli import main

raise SystemExit(main())
