# SPDX-License-Identifier: Apache-2.0
"""coloco.deploy.records: what a run produced: records, summaries, plots."""
