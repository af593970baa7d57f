#!/usr/bin/env python3
"""Writes bunny_ring_1000.txt, the transforms file of kerr_bunny_ring.toml: 1000 copies
of the Stanford bunny on a thick ring around a Kerr hole (axis +y), one per line as
"tx ty tz rx ry rz s" (docs/scenes.md, type = "instances").

Radii 9..34 M with area-uniform density, a thickness of +-1.5 M about the equatorial
plane, random yaw, a tumble of up to 25 degrees, uniform scales 0.7..1.6. A fixed seed
makes the file reproducible:  python3 make_bunny_ring.py > bunny_ring_1000.txt
"""
import math
import random

rng = random.Random(20230424)
print("# 1000 bunny copies around the hole of kerr_bunny_ring.toml; made by make_bunny_ring.py")
for k in range(1000):
    r = math.sqrt(rng.uniform(9.0**2, 34.0**2))
    phi = rng.uniform(0.0, 2.0 * math.pi)
    x, z = r * math.cos(phi), r * math.sin(phi)
    y = rng.uniform(-1.5, 1.5)
    rx, ry, rz = rng.uniform(-25, 25), rng.uniform(0, 360), rng.uniform(-25, 25)
    s = rng.uniform(0.7, 1.6)
    print(f"{x:.4f} {y:.4f} {z:.4f}  {rx:.2f} {ry:.2f} {rz:.2f}  {s:.4f}")
