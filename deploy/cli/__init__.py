# SPDX-License-Identifier: Apache-2.0
"""coloco.deploy.cli: the coloco sub-commands, one module each."""
