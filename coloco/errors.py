# SPDX-License-Identifier: Apache-2.0
"""Errors shared across coloco's packages."""

from __future__ import annotations


class ConfigError(ValueError):
    """A scenario, network-profile or other input file that is wrong.

    The message is one line naming the file, the field (dotted path, e.g. ``agents[1].start``)
    and the reason; the command line prints it and exits with status 2, starting nothing.
    """

    def __init__(self, file: str, field: str, reason: str):
        self.file = file
        self.field = field
        self.reason = reason
        where = f"{file}: {field}" if field else file
        super().__init__(f"{where}: {reason}")
