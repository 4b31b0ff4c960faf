#!/usr/bin/env python3
"""Writes the circle maps of the reference cross-check (run once; the maps are committed).

The `wide` map's circles come from random.Random(99), as the cross-check first drew them."""
import os, random

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "maps")


def circle_map(name, bounds, start, goal, tol, circles):
    s = (f'name = "{name}"\nbounds = {{ min = [{bounds[0]!r}, {bounds[1]!r}], max = [{bounds[2]!r}, {bounds[3]!r}] }}\n'
         f"start = [{start[0]!r}, {start[1]!r}]\ngoal = [{goal[0]!r}, {goal[1]!r}]\ngoal_tolerance = {tol!r}\n")
    for (x, y, r) in circles:
        s += f'\n[[obstacles]]\nshape = "circle"\ncenter = [{x!r}, {y!r}]\nradius = {r!r}\n'
    with open(os.path.join(HERE, f"{name}.toml"), "w") as f:
        f.write(s)


gen = random.Random(99)
many = []
for _ in range(25):
    x, y, r = gen.uniform(2.0, 18.0), gen.uniform(-8.0, 8.0), gen.uniform(0.3, 1.4)
    if ((x - 1.0) ** 2 + (y + 9.0) ** 2) ** 0.5 > r + 0.5 and ((x - 19.0) ** 2 + (y - 9.0) ** 2) ** 0.5 > r + 0.5:
        many.append((x, y, r))
circle_map("tutorial_copy", [0.0, 0.0, 10.0, 10.0], [0.5, 0.5], [9.5, 9.5], 0.5,
           [(3.0, 3.0, 1.5), (6.5, 6.0, 1.8), (3.0, 7.5, 1.2), (7.5, 2.5, 1.2)])
circle_map("wide", [0.0, -10.0, 20.0, 10.0], [1.0, -9.0], [19.0, 9.0], 0.8, many)
circle_map("offset", [-5.0, 3.0, 2.0, 9.5], [-4.5, 3.5], [1.5, 9.0], 0.3, [(-1.5, 6.0, 1.1), (0.5, 4.5, 0.6)])
circle_map("empty", [0.0, 0.0, 4.0, 4.0], [0.2, 0.2], [3.8, 3.8], 0.4, [])
