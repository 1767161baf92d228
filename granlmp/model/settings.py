"""Run settings: how long and how finely to integrate, in the paper's dimensionless time tau."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

from ..errors import SettingsError
from . import validate as v

#: Smallest timestep accepted, in tau: far below any useful step (a contact lasts ~10 tau), and far
#: above where dt in seconds would lose precision or underflow.
MIN_DT_TAU = 1e-9


@dataclass(frozen=True)
class RunSettings:
    """How long and how finely to integrate, in the paper's tau.

    Parameters
    ----------
    dt_tau : float
        Timestep in tau (default 0.01).
    tau_end : float
        Simulated duration in tau (default 400).
    frame_every_tau : float
        Interval between stored frames in tau (default 0.5); rounded to a
        whole number of steps, and to at most the whole run.

    The run is rounded up to a whole number of frames, so that its last
    step is always stored: ``n_steps`` is a multiple of ``frame_stride``.
    Errors name the field (``run setting dt_tau must be ...``); the command line says which flag it was.
    """

    dt_tau: float = 0.01
    tau_end: float = 400.0
    frame_every_tau: float = 0.5

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise SettingsError(f"run setting {f.name} must be a finite number, got {value!r}")
            if value <= 0:
                raise SettingsError(f"run setting {f.name} must be > 0, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        if self.dt_tau < MIN_DT_TAU:
            raise SettingsError(f"run setting dt_tau must be at least {MIN_DT_TAU:g} tau, got {self.dt_tau!r}")
        if self.tau_end < self.dt_tau:
            raise SettingsError(f"run setting tau_end ({self.tau_end!r}) must be at least one timestep "
                                f"dt_tau ({self.dt_tau!r})")
        if not math.isfinite(self.tau_end / self.dt_tau):
            raise SettingsError(f"run setting tau_end ({self.tau_end!r}) is more timesteps dt_tau ({self.dt_tau!r}) "
                                f"than can be counted")

    @property
    def frame_stride(self) -> int:
        """Steps between stored frames: frame_every_tau / dt_tau rounded, at least 1, at most the run."""
        steps = max(1, round(self.tau_end / self.dt_tau))
        # min before round: a frame interval of 1e308 tau overflows the division, and means "one frame"
        return min(steps, max(1, round(min(self.frame_every_tau / self.dt_tau, steps))))

    @property
    def n_steps(self) -> int:
        """Number of timesteps: tau_end / dt_tau rounded, then up to a whole number of frames."""
        steps = max(1, round(self.tau_end / self.dt_tau))
        return -(-steps // self.frame_stride) * self.frame_stride

    @property
    def n_frames(self) -> int:
        """Frames stored: one at t = 0 and one every ``frame_stride`` steps."""
        return self.n_steps // self.frame_stride + 1

    def to_dict(self) -> dict:
        """The [run] table of a scene file."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "[run]") -> "RunSettings":
        v.keys(where, v.table(where, data), required=set(), optional={f.name for f in fields(cls)})
        return cls(**data)
