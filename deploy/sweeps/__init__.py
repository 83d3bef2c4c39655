# SPDX-License-Identifier: Apache-2.0
"""coloco.deploy.sweeps: sweeps and studies."""
