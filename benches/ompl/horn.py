#!/usr/bin/env python3
"""Writes OMPL's kinematic-chain benchmark as an rrtrace map: the "horn" environment and chain of
ompl/demos/KinematicChain.h (Gipson and Moll, BSD licence), rebuilt from the demo's formulas.

    python3 benches/ompl/horn.py 7 > maps/horn/horn7.toml     # (and 15, 25)

The chain has `n` zero-width links of length 1/n, based at the origin, joints wrapping; the
horn is two chains of n-1 wall segments, eps = ln(n)/n apart at the mouth. The start is
(0, pi/n, ..., pi/n), curled inside the horn; the goal is (pi - 0.001, 0, ..., 0), the chain
stretched out along the other wall. OMPL's demo adds a 0.001-long tip segment to the chain; it
changes nothing a check of the links themselves would not catch.
"""
import math
import sys


def horn(d, eps):
    """createHornEnvironment(d, eps): the lower wall then the upper one."""
    segments = []
    w = 1.0 / d
    for y0, scale in ((-eps, w * (1.0 + math.pi * eps)), (eps, w * (1.0 - math.pi * eps))):
        x, y, theta = w, y0, 0.0
        for _ in range(d - 1):
            theta += math.pi / d
            xn, yn = x + math.cos(theta) * scale, y + math.sin(theta) * scale
            segments.append(((x, y), (xn, yn)))
            x, y = xn, yn
    return segments


def main():
    n = int(sys.argv[1])
    if n < 2:
        sys.exit("horn.py: the chain needs at least 2 links")
    eps = math.log(n) / n
    segments = horn(n, eps)
    start = [0.0] + [math.pi / n] * (n - 1)
    goal = [math.pi - 0.001] + [0.0] * (n - 1)
    xs = [p[0] for s in segments for p in s] + [-1.0, 1.0]
    ys = [p[1] for s in segments for p in s] + [-1.0, 1.0]
    pad = 0.05
    f = lambda v: repr(float(v))
    out = []
    out.append(f"# OMPL's kinematic-chain benchmark (demos/KinematicChain.h), {n} links: written by")
    out.append(f"# benches/ompl/horn.py {n}. Zero-width links of length 1/{n} from the origin, the horn's")
    out.append(f"# {len(segments)} wall segments (eps = ln({n})/{n}), start curled inside it, goal stretched out.")
    out.append(f'name = "horn{n}"')
    out.append(f"bounds = {{ min = [{f(min(xs) - pad)}, {f(min(ys) - pad)}], max = [{f(max(xs) + pad)}, {f(max(ys) + pad)}] }}")
    out.append("start = [" + ", ".join(f(v) for v in start) + "]")
    out.append("goal = [" + ", ".join(f(v) for v in goal) + "]")
    out.append("goal_tolerance = 0.001")
    out.append("")
    out.append("[robot]")
    out.append('kind = "arm"')
    out.append("base = [0.0, 0.0]")
    out.append("links = [" + ", ".join([f(1.0 / n)] * n) + "]")
    out.append("link_radius = 0.0")
    out.append("self_collision = true")
    for (a, b) in segments:
        out.append("")
        out.append("[[obstacles]]")
        out.append('shape = "segment"')
        out.append(f"a = [{f(a[0])}, {f(a[1])}]")
        out.append(f"b = [{f(b[0])}, {f(b[1])}]")
    print("\n".join(out))


if __name__ == "__main__":
    main()
