"""Where the beam cell's cameras stand: the default placements, which a task file may replace
(key ``cameras``). Apart from ``camera`` so that reading a task file needs no open3d."""

from __future__ import annotations

Placements = tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...]
"""Eye and target (m, world) of each camera."""
CAMERAS: Placements = (((0.75, -1.05, 0.7), (0.15, -0.5, 0.0)), ((0.95, 1.0, 0.8), (0.3, 0.35, 0.0)),
                       ((-0.55, 0.05, 0.9), (0.15, -0.55, 0.0)))
"""Eye and target (m) of the cameras: the assembly area's; the input area's and the table
spots' (where a dropped peg lands); and the assembly area's from behind the robot (the end
faces that face +y and -x: without it a beam of D1 knocked 7 mm along its axis showed its free
end face by 5 to 11 points, too few to tell the knock)."""
