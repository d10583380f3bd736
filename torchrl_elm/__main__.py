"""``python -m torchrl_elm`` runs the CLI."""

from __future__ import annotations

import sys

from torchrl_elm.cli import main

sys.exit(main())
