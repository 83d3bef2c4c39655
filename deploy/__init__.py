# SPDX-License-Identifier: Apache-2.0
"""Scenario files, run drivers, the command line and the launcher."""
