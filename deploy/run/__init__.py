# SPDX-License-Identifier: Apache-2.0
"""coloco.deploy.run: running a scenario: launcher, processes, one-process loops, replay."""
