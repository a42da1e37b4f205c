#!/usr/bin/env python3
"""Generates obj1..3.json (hull points and grasp points). The simulator computes the true normals itself."""
import json, math
import numpy as np

def prism_xy(poly, h):  # polygon in xy extruded along z in [-h/2, h/2]
    return [[round(x, 6), round(y, 6), round(z, 6)] for (x, y) in poly for z in (-h / 2, h / 2)]

def prism_xz(poly, L):  # polygon in xz extruded along y in [-L, L]
    return [[round(x, 6), round(y, 6), round(z, 6)] for (x, z) in poly for y in (-L, L)]

def halfplane_polygon(facets):
    # facets: (point, normal angle deg); polygon = intersection of n.(x - p) <= 0
    lines = [(np.array(p), np.array([math.cos(math.radians(a)), math.sin(math.radians(a))])) for p, a in facets]
    verts = []
    for i in range(len(lines)):
        for j in range(i + 1, len(lines)):
            (p1, n1), (p2, n2) = lines[i], lines[j]
            A = np.array([n1, n2])
            if abs(np.linalg.det(A)) < 1e-9:
                continue
            x = np.linalg.solve(A, np.array([n1 @ p1, n2 @ p2]))
            if all(n @ (x - p) <= 1e-9 for p, n in lines):
                verts.append(x)
    c = np.mean(verts, axis=0)
    verts.sort(key=lambda v: math.atan2(v[1] - c[1], v[0] - c[0]))
    return [tuple(v) for v in verts]

def obj(name, desc, material, mass, mu, parts, grasp, placement):
    return {"version": 1, "name": name, "description": desc, "material": material, "mass": mass, "mu": mu,
            "parts": parts, "placement": placement,
            "grasp_points": {k: [round(c, 6) for c in v] for k, v in grasp.items()}}

H = 0.07
# Adjacent fingers' grasp points are at least one tip diameter plus 1 mm apart (the Allegro tip sphere's
# radius is 12 mm), so that the tips do not overlap: PITCH.
PITCH = 0.025
# obj1: convex polygon prism; each finger on its own facet, facets flatter or steeper than a round object's
g1 = {"index": (0.035, 0.028), "middle": (0.036, 0.0), "ring": (0.027, -0.028), "thumb": (-0.035, 0.0)}
poly1 = halfplane_polygon([
    (g1["index"], 5.0), (g1["middle"], -15.0), (g1["ring"], -25.0), (g1["thumb"], 195.0),
    ((0.0, 0.042), 90.0), ((0.0, -0.042), -90.0), ((-0.025, 0.032), 140.0), ((-0.027, -0.03), -130.0),
])
o1 = obj("obj1", "convex octagonal prism, 7 cm high, one facet per finger", "tape", 0.12, 0.55,
         [{"type": "hull", "points": prism_xy(poly1, H)}],
         {k: (x, y, 0.0) for k, (x, y) in g1.items()}, {"x": 0.0, "y": 0.0, "yaw": 0.0})

# obj2: trapezoid prism (cross-section in xz), finger face inclined 15 deg, thumb face 10 deg
t_f, t_t = math.radians(15.0), math.radians(10.0)
xf, xt = 0.036, -0.036  # face x at z = 0
poly2 = [(xf + H / 2 * math.tan(t_f), -H / 2), (xf - H / 2 * math.tan(t_f), H / 2),
         (xt + H / 2 * math.tan(t_t), H / 2), (xt - H / 2 * math.tan(t_t), -H / 2)]
o2 = obj("obj2", "trapezoid prism (wedge faces inclined 15 and 10 deg), 7 cm high, 8 cm long", "paper", 0.10, 0.38,
         [{"type": "hull", "points": prism_xz(poly2, 0.04)}],
         {"index": (xf, PITCH, 0.0), "middle": (xf, 0.0, 0.0), "ring": (xf, -PITCH, 0.0), "thumb": (xt, 0.0, 0.0)},
         {"x": 0.0, "y": 0.0, "yaw": 0.0})

# obj3: block with a horizontal V-groove along each grasped face (compound of a box and four wedges)
a, d, L = 0.038, 0.012, 0.04
core = {"type": "box", "half_extents": [a - d, L, H / 2], "position": [0.0, 0.0, 0.0], "rpy": [0.0, 0.0, 0.0]}
def wedge(s, up):
    zs = H / 2 if up else -H / 2
    return {"type": "hull", "points": prism_xz([(s * (a - d), 0.0), (s * a, zs), (s * (a - d), zs)], L)}
tilt = math.atan2(d, H / 2)
def on_wall(s, z):  # x of the wall at height z (|z| from the groove apex)
    return s * (a - d + d * abs(z) / (H / 2))
o3 = obj("obj3", "block with a V-groove along the finger face and the thumb face, compound of a box and four wedges",
         "tape", 0.14, 0.6, [core, wedge(1, True), wedge(1, False), wedge(-1, True), wedge(-1, False)],
         {"index": (on_wall(1, -0.008), PITCH, -0.008), "middle": (on_wall(1, -0.008), 0.0, -0.008),
          "ring": (on_wall(1, -0.008), -PITCH, -0.008), "thumb": (on_wall(-1, -0.006), 0.0, -0.006)},
         {"x": 0.0, "y": 0.0, "yaw": 0.0})
for o in (o1, o2, o3):
    with open(o["name"] + ".json", "w") as f:
        json.dump(o, f, indent=1)
        f.write("\n")
for k, p in g1.items():
    for q, a in [(g1["index"], 5.0), (g1["middle"], -15.0), (g1["ring"], -25.0), (g1["thumb"], 195.0), ((0.0, 0.042), 90.0), ((0.0, -0.042), -90.0), ((-0.025, 0.032), 140.0), ((-0.027, -0.03), -130.0)]:
        n = np.array([math.cos(math.radians(a)), math.sin(math.radians(a))])
        assert n @ (np.array(p) - np.array(q)) <= 1e-9, (k, a)
print([tuple(round(c, 4) for c in v) for v in poly1])
