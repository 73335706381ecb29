#!/usr/bin/python3
"""Writes disc.stl: a closed disc (cylinder) of radius 5 mm and height 0.4 mm, 48 facets
around, centred on the origin, bottom at z = 0. ASCII STL, outward normals, counter-clockwise
facets seen from outside. Run: /usr/bin/python3 make_disc_stl.py > disc.stl"""
import math

R, H, N = 5.0, 0.4, 48


def facet(n, a, b, c):
    print("  facet normal %.6f %.6f %.6f" % n)
    print("    outer loop")
    for p in (a, b, c):
        print("      vertex %.6f %.6f %.6f" % p)
    print("    endloop")
    print("  endfacet")


print("solid disc")
ring = [(R * math.cos(2 * math.pi * k / N), R * math.sin(2 * math.pi * k / N)) for k in range(N)]
for k in range(N):
    (x0, y0), (x1, y1) = ring[k], ring[(k + 1) % N]
    facet((0, 0, 1), (0, 0, H), (x0, y0, H), (x1, y1, H))    # top
    facet((0, 0, -1), (0, 0, 0), (x1, y1, 0), (x0, y0, 0))   # bottom
    mid = 2 * math.pi * (k + 0.5) / N
    n = (math.cos(mid), math.sin(mid), 0)
    facet(n, (x0, y0, 0), (x1, y1, 0), (x1, y1, H))          # side
    facet(n, (x0, y0, 0), (x1, y1, H), (x0, y0, H))
print("endsolid disc")
