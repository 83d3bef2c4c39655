# SPDX-License-Identifier: Apache-2.0
"""The clock of a walk: the 1 ms tick, the MPC sample, the gait domain and how long the walk lasts."""

from __future__ import annotations

from dataclasses import dataclass

#: One lockstep tick of every world and role (s).
TICK_S = 1e-3


@dataclass(frozen=True)
class Timing:
    """Ticks of one walk.

    Attributes:
        dt: tick length (s).
        sample_time: MPC sample time T_s (s), a whole number of ticks.
        ticks_per_sample: ticks per MPC sample (T_s / dt).
        samples_per_domain: MPC samples per gait domain (n_g).
        total_ticks: ticks of the whole walk (walk and settle domains).
    """

    dt: float
    sample_time: float
    ticks_per_sample: int
    samples_per_domain: int
    total_ticks: int

    @classmethod
    def of_walk(cls, sample_time: float, samples_per_domain: int, domains: int, dt: float = TICK_S) -> Timing:
        """The timing of ``domains`` domains of ``samples_per_domain`` samples of ``sample_time`` seconds."""
        ticks_per_sample = round(sample_time / dt)
        return cls(dt, sample_time, ticks_per_sample, samples_per_domain,
                   domains * samples_per_domain * ticks_per_sample)  # fmt: skip

    @property
    def ticks_per_domain(self) -> int:
        return self.ticks_per_sample * self.samples_per_domain

    @property
    def total_samples(self) -> int:
        return self.total_ticks // self.ticks_per_sample

    @property
    def domains(self) -> int:
        """Domains of the whole walk (walk and settle domains)."""
        return self.total_ticks // self.ticks_per_domain
