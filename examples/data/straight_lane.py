#!/usr/bin/env python3
"""Writes straight-lane.csv: 40 UST-10LX scans (40 Hz) of a robot driving down
a straight corn lane 0.76 m wide, 8 cm left of the centre, nose 4 deg toward the
right row, at 0.7 m/s. Stalks 18-30 mm every ~0.1 m, 13 mm range noise, 1 %
dropouts. Deterministic: `python3 straight_lane.py > straight-lane.csv`."""
import math
import random

random.seed(2026)
WIDTH, OFFSET, HEADING, SPEED = 0.76, 0.08, math.radians(-4.0), 0.7
stalks = []
for side in (1, -1):
    x = -1.0
    while x < 8.0:
        stalks.append((x, side * WIDTH / 2 + random.uniform(-0.01, 0.01), random.uniform(0.009, 0.015)))
        x += random.uniform(0.07, 0.13)


def cast(ox, oy, dx, dy):
    best = None
    for cx, cy, r in stalks:
        fx, fy = ox - cx, oy - cy
        b = fx * dx + fy * dy
        disc = b * b - (fx * fx + fy * fy - r * r)
        if disc >= 0:
            t = -b - math.sqrt(disc)
            if t > 0 and (best is None or t < best):
                best = t
    return best


for k in range(40):
    ox = SPEED * 0.025 * k * math.cos(HEADING)
    oy = OFFSET + SPEED * 0.025 * k * math.sin(HEADING)
    ranges = []
    for i in range(1081):
        a = HEADING + math.radians((i - 540) * 0.25)
        t = cast(ox, oy, math.cos(a), math.sin(a))
        if t is None or t > 10.0 or random.random() < 0.01:
            ranges.append("nan")
        else:
            ranges.append(f"{t + random.gauss(0, 0.013):.3f}")
    print(",".join(ranges))
