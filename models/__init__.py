# SPDX-License-Identifier: Apache-2.0
"""Pure computation: the interconnected LIP network, gait schedule, footholds, support
polygons, Bézier curves and the robot description. No I/O, no bus."""
