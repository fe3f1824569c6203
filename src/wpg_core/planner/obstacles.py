"""Obstacles on the floor (circles and convex polygons) and the contract's obstacle file."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import read_yaml
from .distance import distance_to_obstacle
from .errors import PlannerError


@dataclass(frozen=True)
class Obstacle:
    """A circle (center, radius) or a convex polygon (vertices, CCW) on the floor in ``world``."""

    kind: str
    vertices: np.ndarray  # polygon (n, 2) CCW, or the circle centre (1, 2)
    radius: float = 0.0

    @property
    def center(self) -> np.ndarray:
        return self.vertices.mean(axis=0)

    @property
    def bound(self) -> float:
        """Radius of a circle about ``center`` that holds the obstacle."""
        return self.radius + float(np.max(np.linalg.norm(self.vertices - self.center, axis=1)))

    def contains(self, p) -> bool:
        return bool(distance_to_obstacle(np.asarray(p, float)[None, None, :], self)[0] <= 0.0)


def circle(center, radius) -> Obstacle:
    c = np.asarray(center, dtype=float).reshape(1, 2)
    if not (np.all(np.isfinite(c)) and math.isfinite(radius) and radius > 0):
        raise PlannerError(
            f"circle center {list(np.ravel(c))} radius {radius}: need finite numbers and radius > 0"
        )
    return Obstacle("circle", c, float(radius))


def polygon(vertices) -> Obstacle:
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.all(np.isfinite(v)):
        raise PlannerError(f"polygon {np.round(v, 4).tolist()}: need >= 3 finite [x, y] points")
    area2 = float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
    if abs(area2) < 1e-12:
        raise PlannerError(f"polygon {v.tolist()}: zero area")
    if area2 < 0:
        v = v[::-1].copy()
    e = np.roll(v, -1, axis=0) - v
    cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    if np.any(cross < -1e-12):
        raise PlannerError(f"polygon {v.tolist()}: not convex")
    return Obstacle("polygon", v)


def obstacles_from_dict(raw, source: str = "") -> list[Obstacle]:
    """The contract's obstacle file, parsed:
    ``obstacles: [{circle: {center, radius}}, {polygon: [...]}]``."""
    where = f"{source}: " if source else ""
    if not isinstance(raw, dict) or not isinstance(raw.get("obstacles"), list):
        raise PlannerError(f"{where}expected a mapping with a list 'obstacles'")
    out = []
    for n, item in enumerate(raw["obstacles"], start=1):
        try:
            if isinstance(item, dict) and set(item) == {"circle"}:
                c = item["circle"]
                out.append(circle(c["center"], float(c["radius"])))
            elif isinstance(item, dict) and set(item) == {"polygon"}:
                out.append(polygon(item["polygon"]))
            else:
                raise PlannerError(f"expected {{circle: ...}} or {{polygon: ...}}, got {item!r}")
        except PlannerError as exc:
            raise PlannerError(f"{where}obstacle {n}: {exc}") from None
        except (KeyError, TypeError, ValueError) as exc:
            raise PlannerError(f"{where}obstacle {n}: bad value ({exc!r})") from None
    return out


def load_obstacles(path) -> list[Obstacle]:
    """Read an obstacle file (YAML, :func:`obstacles_from_dict`); one-line PlannerError."""
    path = Path(path)
    raw = read_yaml(path, str(path), PlannerError, mapping=False)
    return obstacles_from_dict(raw, str(path))
