"""The well path: survey stations interpolated by minimum curvature.

Conventions (SI inside, degrees only in the configuration): measured depth ``md`` (m) along
the hole from the top; inclination theta from the vertical (0 down, 90 horizontal);
azimuth phi from north towards east.  The unit tangent pointing down the hole is

    t = (sin theta cos phi, sin theta sin phi, cos theta)      in (north, east, TVD).

Between two stations the minimum-curvature method puts the hole on a circular arc: the
dogleg beta = angle(t1, t2), the curvature kappa = beta / (md2 - md1) is constant and the
tangent turns in the plane of t1, t2 (spherical interpolation)

    t(f) = [sin((1 - f) beta) t1 + sin(f beta) t2] / sin beta,   f = (md - md1)/(md2 - md1),

so the position is the arc's, r(f) = r1 + L/(beta sin beta) [(cos((1-f) beta) - cos beta) t1
+ (1 - cos(f beta)) t2], which at f = 1 is the classic r1 + L/2 (t1 + t2) tan(beta/2)/(beta/2)
(L = md2 - md1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drillstring.config import Config, ConfigError

__all__ = ["WellPath", "require_vertical"]

# below this dogleg (rad) an interval is straight (sin(f beta)/sin(beta) -> f)
_STRAIGHT = 1e-9


def _tangent(inclination: np.ndarray, azimuth: np.ndarray) -> np.ndarray:
    """Unit tangents (n, 3) in (north, east, TVD) from inclination and azimuth, rad."""
    s = np.sin(inclination)
    return np.column_stack([s * np.cos(azimuth), s * np.sin(azimuth), np.cos(inclination)])


@dataclass(frozen=True)
class WellPath:
    """A well path by minimum curvature.

    Attributes
    ----------
    md : measured depths of the stations, m, strictly increasing from 0
    inclination, azimuth : at the stations, rad
    """

    md: np.ndarray
    inclination: np.ndarray
    azimuth: np.ndarray

    def __post_init__(self) -> None:
        t = _tangent(self.inclination, self.azimuth)
        # 2 asin(|t2 - t1| / 2): accurate for small doglegs, where arccos is not
        beta = 2.0 * np.arcsin(np.clip(np.linalg.norm(t[1:] - t[:-1], axis=1) / 2.0, 0, 1))
        object.__setattr__(self, "_t", t)
        object.__setattr__(self, "_beta", beta)
        object.__setattr__(self, "_stations", self._station_positions())

    @classmethod
    def from_survey(cls, survey: list[list[float]], length: float) -> WellPath:
        """The trajectory of a configuration's survey ([md m, inclination deg, azimuth deg]
        rows); an empty survey is a vertical well of ``length`` m."""
        if not survey:
            survey = [[0.0, 0.0, 0.0], [float(length), 0.0, 0.0]]
        s = np.asarray(survey, dtype=float)
        return cls(md=s[:, 0].copy(), inclination=np.radians(s[:, 1]),
                   azimuth=np.radians(s[:, 2]))

    @classmethod
    def of_config(cls, cfg: Config) -> WellPath:
        """The trajectory of ``cfg.trajectory`` (vertical when its survey is empty)."""
        return cls.from_survey(cfg.trajectory.survey, cfg.length)

    @property
    def dogleg(self) -> np.ndarray:
        """Dogleg beta of each interval between stations, rad."""
        return self._beta

    @property
    def curvature(self) -> np.ndarray:
        """Curvature kappa = beta / (md2 - md1) of each interval, rad/m."""
        return self._beta / np.diff(self.md)

    @property
    def is_vertical(self) -> bool:
        return bool(np.all(self.inclination == 0.0))

    @property
    def total_depth(self) -> float:
        """Measured depth of the last station, m."""
        return float(self.md[-1])

    def interval(self, md: np.ndarray) -> np.ndarray:
        """Index of the interval between stations that holds each ``md`` (the last interval
        beyond the last station, the first above the top)."""
        i = np.searchsorted(self.md, np.asarray(md, dtype=float), side="right") - 1
        return np.clip(i, 0, self.md.size - 2)

    def _parts(self, md, interval):
        md = np.asarray(md, dtype=float)
        i = self.interval(md) if interval is None else np.asarray(interval)
        length = self.md[i + 1] - self.md[i]
        f = (md - self.md[i]) / length
        beta = self._beta[i]
        return i, f, beta, length, self._t[i], self._t[i + 1]

    def tangent(self, md, interval=None) -> tuple[np.ndarray, np.ndarray]:
        """Unit tangent t (..., 3) and its derivative dt/ds (..., 3, 1/m) at ``md`` (m) on the
        arc of ``interval`` (default: the interval holding md; an arc may be continued past
        its stations)."""
        _, f, beta, length, t1, t2 = self._parts(md, interval)
        straight = beta < _STRAIGHT
        b = np.where(straight, 1.0, beta)
        sb = np.sin(b)
        c1 = np.where(straight, 1.0 - f, np.sin((1.0 - f) * b) / sb)
        c2 = np.where(straight, f, np.sin(f * b) / sb)
        t = c1[..., None] * t1 + c2[..., None] * t2
        t = t / np.linalg.norm(t, axis=-1, keepdims=True)
        d1 = np.where(straight, -1.0, -b * np.cos((1.0 - f) * b) / sb) / length
        d2 = np.where(straight, 1.0, b * np.cos(f * b) / sb) / length
        dt = np.where(straight[..., None], 0.0, d1[..., None] * t1 + d2[..., None] * t2)
        return t, dt

    def _station_positions(self) -> np.ndarray:
        beta, length = self._beta, np.diff(self.md)
        half = beta / 2.0
        ratio = np.where(beta < _STRAIGHT, 1.0, np.tan(half) / np.where(half > 0, half, 1.0))
        steps = (length * ratio / 2.0)[:, None] * (self._t[:-1] + self._t[1:])
        return np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])

    def position(self, md) -> np.ndarray:
        """Position (north, east, TVD) of the hole at ``md``, m, shape (..., 3)."""
        i, f, beta, length, t1, t2 = self._parts(md, None)
        straight = beta < _STRAIGHT
        b = np.where(straight, 1.0, beta)
        k = length / (b * np.sin(np.where(straight, 1.0, b)))
        c1 = np.where(straight, f * length, k * (np.cos((1.0 - f) * b) - np.cos(b)))
        c2 = np.where(straight, 0.0, k * (1.0 - np.cos(f * b)))
        return self._stations[i] + c1[..., None] * t1 + c2[..., None] * t2

    def angles(self, md) -> tuple[np.ndarray, np.ndarray]:
        """Inclination and azimuth at ``md``, rad (azimuth in [0, 2 pi); at an inclination
        of 0 that of the interval's stations)."""
        t, _ = self.tangent(md)
        inc = np.arccos(np.clip(t[..., 2], -1.0, 1.0))
        azi = np.mod(np.arctan2(t[..., 1], t[..., 0]), 2.0 * np.pi)
        i = self.interval(md)
        return inc, np.where(np.hypot(t[..., 0], t[..., 1]) < 1e-12, self.azimuth[i], azi)

    def dogleg_severity(self, per: float = 30.0) -> np.ndarray:
        """Dogleg severity of each interval, degrees per ``per`` m (30 m: the field unit)."""
        return np.degrees(self.curvature) * per


def require_vertical(cfg: Config, what: str) -> None:
    """Refuse a deviated well in a model of a vertical one (``what``, e.g. 'the
    axial-torsional dynamics'): ConfigError naming ``trajectory.survey``."""
    if cfg.trajectory.is_vertical:
        return
    inc = max(row[1] for row in cfg.trajectory.survey)
    raise ConfigError(f"config: trajectory.survey: {what} model a vertical well only, and this "
                      f"survey is inclined up to {inc:g} deg (`drillstring torque-drag` "
                      f"computes its hook loads and torques)", parameter="trajectory.survey")
