# SPDX-License-Identifier: Apache-2.0
"""The event-based supervisory MPC (paper Sec. 3) and the individual-MPC baseline, as plain
classes: inputs in, plans out. No transport code."""
