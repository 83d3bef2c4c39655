# SPDX-License-Identifier: Apache-2.0
"""Per-robot controllers as plain classes (the COP-tracking LIP agent and the whole-body QP
virtual-constraint controller of paper Sec. 4). No transport code."""
