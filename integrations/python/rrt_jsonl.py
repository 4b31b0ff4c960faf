#!/usr/bin/env python3
"""A planner outside rrtrace, in plain Python, recorded by rrtrace through its JSON Lines stream.

The tutorial's RRT (uniform sampling with goal bias, nearest by linear scan, steer by `step`,
the exact segment-circle check) on an rrtrace map with circular obstacles, writing one JSON
object a line as it plans: the header, then every sample, nearest node, steer, rejected edge,
node and the result, in the schema of docs/format.md. Nothing here imports rrtrace:

    python3 integrations/python/rrt_jsonl.py maps/tutorial.toml --seed 3 \\
      | rrtrace record --events - --mcap py.mcap --rrd py.rrd
    rrtrace inspect py.mcap && rrtrace render py.mcap --out py.png

Python's standard library only (tomllib: Python 3.11 or later).
"""

import argparse
import json
import math
import random
import sys
import tomllib


def seg_hits_circle(a, b, c, r):
    """The tutorial's exact test: does the segment a-b come within r of c?"""
    (ax, ay), (bx, by), (cx, cy) = a, b, c
    dx, dy = bx - ax, by - ay
    fx, fy = ax - cx, ay - cy
    seg_len2 = dx * dx + dy * dy
    if seg_len2 == 0:
        return fx * fx + fy * fy <= r * r
    t = max(0.0, min(1.0, -(fx * dx + fy * dy) / seg_len2))
    px, py = ax + t * dx - cx, ay + t * dy - cy
    return px * px + py * py <= r * r


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("map", help="an rrtrace map (point robot, circle obstacles)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--step", type=float, default=0.5)
    ap.add_argument("--goal-bias", type=float, default=0.05)
    ap.add_argument("--max-iter", type=int, default=5000)
    args = ap.parse_args()

    with open(args.map, "rb") as f:
        source_bytes = f.read()
    source = source_bytes.decode("utf-8")
    world = tomllib.loads(source)
    circles = []
    for k, o in enumerate(world.get("obstacles", [])):
        if o.get("shape") != "circle":
            sys.exit(f"{args.map}: obstacle {k} is a {o.get('shape')}; this example checks circles only")
        circles.append((k, o["center"], o["radius"]))
    lo, hi = world["bounds"]["min"], world["bounds"]["max"]
    start, goal, tol = world["start"], world["goal"], world["goal_tolerance"]
    params = {"step": args.step, "goal_bias": args.goal_bias, "max_iter": args.max_iter}
    rng = random.Random(args.seed)
    out = sys.stdout

    def emit(kind, **fields):
        out.write(json.dumps({"kind": kind, **fields}, separators=(",", ":")) + "\n")

    def hit(a, b):
        return next((k for k, c, r in circles if seg_hits_circle(a, b, c, r)), None)

    emit("header", planner="python_rrt", space="point2", rng="python_random", seed=args.seed,
         params=params, map_source=source, command_line=sys.argv)
    emit("run_started", iteration=0, planner="python_rrt", space="point2", rng="python_random",
         seed=args.seed, params=params, start=start, goal=goal)
    nodes, parents, costs = [list(start)], [None], [0.0]
    emit("node_added", iteration=0, node=0, parent=None, state=start, cost=0.0)
    goal_node, it = None, 0
    while it < args.max_iter and goal_node is None:
        it += 1
        biased = rng.random() < args.goal_bias
        q = list(goal) if biased else [rng.uniform(lo[0], hi[0]), rng.uniform(lo[1], hi[1])]
        emit("sample", iteration=it, state=q, goal_biased=biased)
        near = min(range(len(nodes)), key=lambda k: math.dist(nodes[k], q))
        d = math.dist(nodes[near], q)
        emit("nearest", iteration=it, node=near, distance=d)
        if d == 0:
            continue
        t = min(1.0, args.step / d)
        new = [nodes[near][0] + t * (q[0] - nodes[near][0]), nodes[near][1] + t * (q[1] - nodes[near][1])]
        emit("steer", iteration=it, **{"from": near}, state=new, truncated=t < 1.0)
        obstacle = hit(nodes[near], new)
        if obstacle is not None:
            emit("edge_rejected", iteration=it, **{"from": near}, to=new, obstacle=obstacle, contact=None)
            continue
        node = len(nodes)
        nodes.append(new)
        parents.append(near)
        costs.append(costs[near] + math.dist(nodes[near], new))
        emit("node_added", iteration=it, node=node, parent=near, state=new, cost=costs[node])
        if math.dist(new, goal) <= tol and hit(new, goal) is None:
            goal_node = len(nodes)
            nodes.append(list(goal))
            parents.append(node)
            costs.append(costs[node] + math.dist(new, goal))
            emit("node_added", iteration=it, node=goal_node, parent=node, state=goal, cost=costs[goal_node])
            emit("goal_reached", iteration=it, node=goal_node, cost=costs[goal_node])
    path = []
    at = goal_node
    while at is not None:
        path.append(nodes[at])
        at = parents[at]
    path.reverse()
    emit("finished", iteration=it, outcome="solved" if goal_node is not None else "iteration_budget",
         nodes=len(nodes), path=path, path_length=costs[goal_node] if goal_node is not None else None)


if __name__ == "__main__":
    main()
