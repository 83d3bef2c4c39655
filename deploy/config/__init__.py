# SPDX-License-Identifier: Apache-2.0
"""coloco.deploy.config: scenario files and their schema."""
