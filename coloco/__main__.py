# SPDX-License-Identifier: Apache-2.0
"""``python -m coloco`` is the ``coloco`` command."""

from coloco.cli import main

raise SystemExit(main())
