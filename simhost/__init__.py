# SPDX-License-Identifier: Apache-2.0
"""The simulated worlds that own the clock: the interconnected LIP network and PyBullet."""
