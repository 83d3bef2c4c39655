# SPDX-License-Identifier: Apache-2.0
"""Messages, emulated links, transports (in-memory and Zenoh) and MCAP logs."""
