#!/usr/bin/env python3
"""OMPL's planners, recorded by rrtrace: run an OMPL geometric planner on an rrtrace map and
stream everything an outside observer can see to `rrtrace record` as JSON Lines.

    python3 integrations/ompl/record_ompl.py maps/tutorial.toml --planner RRTConnect --seed 1 \\
      | rrtrace record --events - --mcap ompl.mcap --rrd ompl.rrd
    rrtrace inspect ompl.mcap && rrtrace render ompl.mcap --out ompl.png

Needs the `ompl` package from PyPI (`pip install ompl`, OMPL 2.0 with nanobind bindings) and
Python 3.11 or later (tomllib). Every robot of rrtrace's maps: a point or a disk (OMPL's
RealVectorStateSpace(2)), a polygon body (SE2StateSpace) and an arm (a compound of one SO2 or
bounded RealVector(1) per joint). Collisions are checked exactly: for a point robot by this
script's own geometry (circles, rects, polygons, segments) unless `--checker rrtrace`; for the
other robots, and with `--checker rrtrace`, by `rrtrace check --map MAP` (rrtrace's certified
checker, asked one JSON line per query over a pipe). Costs and distances are OMPL's own metric
(for SE(2): position distance plus 0.5 x heading difference; for an arm: the sum of joint
differences' weights, OMPL's compound metric).

What OMPL lets an outside observer see, and how each becomes events:

- Every state-validity query: we install the `StateValidityChecker`, so each call is a
  `state_checked` event (state, valid).
- Every motion-validity query: we install the `MotionValidator` (the exact segment test, not
  OMPL's default discrete one), so each call is a `motion_checked` event (from, to, valid, the
  obstacle hit). When a rejected motion starts or ends at a known tree node, an `edge_rejected`
  from that node follows, which is what rrtrace's own planners write.
- Iterations: we pass OMPL a `PlannerTerminationCondition` that is a Python function. RRT,
  RRTConnect and RRTstar evaluate it once at the top of each pass of their main loop, so its
  calls count iterations, and at each call the tree is consistent.
- The tree: at each iteration in which some validity query passed (nothing else grows a tree),
  and whenever a rejected motion's endpoint is not yet known, we take a `PlannerData` snapshot
  and diff it against the last one: new vertices become `node_added` (parent from the snapshot's
  edges, tree from which root reaches it), a vertex whose parent changed becomes `rewired`
  (followed by `costs_propagated` for its descendants). Costs are path lengths along the tree.
- The solution: `best_cost` whenever the problem definition's solution improves, then
  `goal_reached` and `finished` with OMPL's solution path and its length.

What it does not see: samples (the Python bindings cannot replace the state sampler, so
uniform and goal-biased draws are invisible), nearest-neighbour queries and steer results (only
their consequences: the motion checked next), RRTstar's near sets and parent candidates (only
the motions it checked and the rewires that resulted), and the order of nodes added within one
iteration beyond what the snapshots between validity queries show.
"""

import argparse
import json
import math
import subprocess
import sys
import tomllib
from collections import deque

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

PLANNERS = {
    "RRT": og.RRT,
    "RRTConnect": og.RRTConnect,
    "RRTstar": og.RRTstar,
    "InformedRRTstar": og.InformedRRTstar,
}
# RRT and RRTConnect stop at their first solution; RRTstar and InformedRRTstar improve it
# until the iteration budget runs out.


# --- exact 2D geometry: touching an obstacle is a collision, as in rrtrace and the tutorial ---


def seg_hits_circle(p, q, c, r):
    """The tutorial's `seg_hits_circle`, as rrtrace computes it."""
    (x1, y1), (x2, y2), (cx, cy) = p, q, c
    dx, dy = x2 - x1, y2 - y1
    l2 = dx * dx + dy * dy
    t = 0.0 if l2 == 0.0 else max(0.0, min(1.0, ((cx - x1) * dx + (cy - y1) * dy) / l2))
    px, py = x1 + t * dx - cx, y1 + t * dy - cy
    return px * px + py * py <= r * r


def orient(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def on_segment(a, b, p):
    return (min(a[0], b[0]) <= p[0] <= max(a[0], b[0])) and (min(a[1], b[1]) <= p[1] <= max(a[1], b[1]))


def segs_touch(p1, p2, q1, q2):
    """Closed segments p1-p2 and q1-q2 share a point."""
    d1, d2 = orient(q1, q2, p1), orient(q1, q2, p2)
    d3, d4 = orient(p1, p2, q1), orient(p1, p2, q2)
    if ((d1 > 0 and d2 < 0) or (d1 < 0 and d2 > 0)) and ((d3 > 0 and d4 < 0) or (d3 < 0 and d4 > 0)):
        return True
    return (
        (d1 == 0 and on_segment(q1, q2, p1))
        or (d2 == 0 and on_segment(q1, q2, p2))
        or (d3 == 0 and on_segment(p1, p2, q1))
        or (d4 == 0 and on_segment(p1, p2, q2))
    )


def point_in_polygon(pts, p):
    """Inside or on the boundary of a simple polygon."""
    n = len(pts)
    for k in range(n):
        a, b = pts[k], pts[(k + 1) % n]
        if orient(a, b, p) == 0 and on_segment(a, b, p):
            return True
    inside = False
    for k in range(n):
        (xa, ya), (xb, yb) = pts[k], pts[(k + 1) % n]
        if (ya > p[1]) != (yb > p[1]):
            x = xa + (p[1] - ya) * (xb - xa) / (yb - ya)
            if p[0] < x:
                inside = not inside
    return inside


class Obstacle:
    """One map obstacle with exact point and segment tests."""

    def __init__(self, index, spec, path):
        self.index = index
        self.shape = spec.get("shape")
        if self.shape == "circle":
            self.c, self.r = spec["center"], spec["radius"]
        elif self.shape == "rect":
            (x0, y0), (x1, y1) = spec["min"], spec["max"]
            self.poly = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
            self.lo, self.hi = (x0, y0), (x1, y1)
        elif self.shape == "polygon":
            self.poly = spec["points"]
        elif self.shape == "segment":
            self.a, self.b = spec["a"], spec["b"]
        else:
            sys.exit(f"{path}: obstacle {index}: shape {self.shape!r} is not one this script checks")

    def contains(self, p):
        if self.shape == "circle":
            return (p[0] - self.c[0]) ** 2 + (p[1] - self.c[1]) ** 2 <= self.r * self.r
        if self.shape == "rect":
            return self.lo[0] <= p[0] <= self.hi[0] and self.lo[1] <= p[1] <= self.hi[1]
        if self.shape == "polygon":
            return point_in_polygon(self.poly, p)
        return orient(self.a, self.b, p) == 0 and on_segment(self.a, self.b, p)

    def hits(self, p, q):
        if self.shape == "circle":
            return seg_hits_circle(p, q, self.c, self.r)
        if self.shape == "segment":
            return segs_touch(p, q, self.a, self.b)
        if self.contains(p) or self.contains(q):
            return True
        n = len(self.poly)
        return any(segs_touch(p, q, self.poly[k], self.poly[(k + 1) % n]) for k in range(n))


class RrtraceChecker:
    """rrtrace's own checker for the map's robot, served by `rrtrace check` over a pipe."""

    def __init__(self, rrtrace, map_path):
        self.proc = subprocess.Popen([rrtrace, "check", "--map", map_path], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, bufsize=1)

    def ask(self, query):
        self.proc.stdin.write(json.dumps(query, separators=(",", ":")) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            sys.exit(f"record_ompl: rrtrace check stopped answering (exit {self.proc.wait()})")
        return json.loads(line)

    def state(self, q):
        a = self.ask({"state": list(q)})
        return a["valid"]

    def motion(self, p, q):
        a = self.ask({"from": list(p), "to": list(q)})
        return (None, None) if a["valid"] else (a.get("obstacle"), a.get("contact"))


class PythonChecker:
    """The point robot's exact checks in this script (no rrtrace needed)."""

    def __init__(self, obstacles, lo, hi):
        self.obstacles, self.lo, self.hi = obstacles, lo, hi

    def state(self, q):
        return self.lo[0] <= q[0] <= self.hi[0] and self.lo[1] <= q[1] <= self.hi[1] and not any(
            o.contains(q) for o in self.obstacles)

    def motion(self, p, q):
        hit = next((o.index for o in self.obstacles if o.hits(p, q)), None)
        return (hit, None)


class Robot:
    """How the map's robot becomes an OMPL state space, and OMPL states coordinates."""

    def __init__(self, world, path):
        spec = world.get("robot", {})
        self.kind = spec.get("kind", "point")
        lo, hi = world["bounds"]["min"], world["bounds"]["max"]
        bounds = ob.RealVectorBounds(2)
        for axis in range(2):
            bounds.setLow(axis, lo[axis])
            bounds.setHigh(axis, hi[axis])
        if self.kind in ("point", "disk"):
            self.space = ob.RealVectorStateSpace(2)
            self.space.setBounds(bounds)
            self.name, self.info = "point2", None
        elif self.kind == "polygon":
            self.space = ob.SE2StateSpace()
            self.space.setBounds(bounds)
            self.name = "se2"
            self.info = {"name": "se2", "dimension": 3, "coordinates": ["x", "y", "theta"], "wraps": [False, False, True]}
        elif self.kind == "arm":
            n = len(spec["links"])
            limits = spec.get("limits") or [None] * n
            self.space = ob.CompoundStateSpace()
            self.wraps = []
            for lim in limits:
                if lim is None:
                    self.space.addSubspace(ob.SO2StateSpace(), 1.0)
                else:
                    joint = ob.RealVectorStateSpace(1)
                    jb = ob.RealVectorBounds(1)
                    jb.setLow(0, lim[0])
                    jb.setHigh(0, lim[1])
                    joint.setBounds(jb)
                    self.space.addSubspace(joint, 1.0)
                self.wraps.append(lim is None)
            self.name = "joints"
            self.info = {"name": "joints", "dimension": n, "coordinates": [f"q{i + 1}" for i in range(n)],
                         "wraps": self.wraps}
        else:
            sys.exit(f"{path}: robot {self.kind!r} is not one this script knows")
        self.scratch = (self.space.allocState(), self.space.allocState())

    def coords(self, s):
        if self.kind == "polygon":
            return (s.getX(), s.getY(), s.getYaw())
        if self.kind == "arm":
            return tuple(s[i].value if w else s[i][0] for i, w in enumerate(self.wraps))
        return (s[0], s[1])

    def set(self, s, q):
        if self.kind == "polygon":
            s.setX(q[0])
            s.setY(q[1])
            s.setYaw(q[2])
        elif self.kind == "arm":
            for i, w in enumerate(self.wraps):
                if w:
                    s[i].value = q[i]
                else:
                    s[i][0] = q[i]
        else:
            s[0], s[1] = q[0], q[1]

    def distance(self, p, q):
        """OMPL's metric between two configurations."""
        a, b = self.scratch
        self.set(a, p)
        self.set(b, q)
        return self.space.distance(a, b)


class Recorder:
    """Writes JSON Lines in rrtrace's event schema (docs/format.md) and keeps the tree model
    the PlannerData snapshots are diffed against."""

    def __init__(self, out, planner, si, robot):
        self.out, self.planner, self.si, self.robot = out, planner, si, robot
        self.iteration = 0
        self.dirty = True  # a validity query passed since the last snapshot
        self.ids = {}  # (tree, coordinates) -> node id
        self.by_coords = {}  # coordinates -> node id (first seen)
        self.states, self.parent, self.tree, self.cost = [], [], [], []
        self.children = []
        self.best = None
        self.stats = {"vertices": 0, "snapshots": 0, "state_checks": 0, "motion_checks": 0, "rejections": 0, "unattributed": 0}

    def emit(self, kind, **fields):
        self.out.write(json.dumps({"kind": kind, **fields}, separators=(",", ":")) + "\n")

    def snapshot(self):
        """Diffs a fresh PlannerData against the model: node_added, rewired, costs_propagated."""
        self.stats["snapshots"] += 1
        self.dirty = False
        pd = ob.PlannerData(self.si)
        self.planner.getPlannerData(pd)
        n = pd.numVertices()
        self.stats["vertices"] = n
        coords, tags = [], []
        for v in range(n):
            vertex = pd.getVertex(v)
            coords.append(self.robot.coords(vertex.getState()))
            tags.append(vertex.getTag())
        adjacent = [[] for _ in range(n)]
        for v in range(n):
            for w in pd.getEdges(v):
                adjacent[v].append(w)
                adjacent[w].append(v)
        # Each tree hangs from a root: the start vertices, then goal vertices (RRTConnect's goal
        # tree) that no start reaches. Edges are followed either way (OMPL points the goal
        # tree's edges at its root).
        parent_of, tree_of = [None] * n, [None] * n
        order = []
        roots = [(pd.getStartIndex(k), 0) for k in range(pd.numStartVertices())]
        roots += [(pd.getGoalIndex(k), 1) for k in range(pd.numGoalVertices())]
        for root, tree in roots:
            if tree_of[root] is not None:
                continue
            tree_of[root] = tree
            queue = deque([root])
            while queue:
                v = queue.popleft()
                order.append(v)
                for w in adjacent[v]:
                    # RRTConnect tags its trees 1 and 2 and links them with one edge once they
                    # meet: a tree does not continue across a change of tag.
                    if tree_of[w] is None and tags[w] == tags[v]:
                        tree_of[w], parent_of[w] = tree, v
                        queue.append(w)
        # Parents before children, so every new node's parent is already known.
        for v in order:
            key = (tree_of[v], coords[v])
            parent = None if parent_of[v] is None else self.ids.get((tree_of[v], coords[parent_of[v]]))
            node = self.ids.get(key)
            if node is None:
                self.add(key, parent)
            elif parent is not None and self.parent[node] is not None and parent != self.parent[node]:
                self.rewire(node, parent)
        if n and pd.numGoalVertices() and hasattr(self.planner, "bestCost"):
            # RRTstar marks its best goal motion; the problem definition only gets the path when
            # solve() returns, so the planner's own best cost is the live figure.
            cost = self.planner.bestCost().value()
            goal = pd.getGoalIndex(0)
            node = self.ids.get((tree_of[goal], coords[goal]))
            if node is not None and math.isfinite(cost) and (self.best is None or cost < self.best):
                self.best = cost
                self.emit("best_cost", iteration=self.iteration, node=node, cost=cost)

    def add(self, key, parent):
        tree, q = key
        node = len(self.states)
        cost = 0.0 if parent is None else self.cost[parent] + self.robot.distance(self.states[parent], q)
        self.ids[key] = node
        self.by_coords.setdefault(q, node)
        self.states.append(q)
        self.parent.append(parent)
        self.tree.append(tree)
        self.cost.append(cost)
        self.children.append([])
        if parent is not None:
            self.children[parent].append(node)
        fields = {"iteration": self.iteration, "node": node, "parent": parent, "state": list(q), "cost": cost}
        if tree:
            fields["tree"] = tree
        self.emit("node_added", **fields)

    def rewire(self, node, new_parent):
        old_parent, old_cost = self.parent[node], self.cost[node]
        self.children[old_parent].remove(node)
        self.children[new_parent].append(node)
        self.parent[node] = new_parent
        self.cost[node] = self.cost[new_parent] + self.robot.distance(self.states[new_parent], self.states[node])
        updated, queue = [], deque(self.children[node])
        while queue:
            d = queue.popleft()
            self.cost[d] = self.cost[self.parent[d]] + self.robot.distance(self.states[self.parent[d]], self.states[d])
            updated.append(d)
            queue.extend(self.children[d])
        self.emit("rewired", iteration=self.iteration, node=node, old_parent=old_parent, new_parent=new_parent,
                  old_cost=old_cost, new_cost=self.cost[node], propagated=len(updated))
        if updated:
            self.emit("costs_propagated", iteration=self.iteration, root=node, nodes=updated,
                      costs=[self.cost[d] for d in updated])

    def node_at(self, q):
        return self.by_coords.get(q)


def ompl_version():
    """The installed `ompl` package's version (the bindings do not say)."""
    try:
        from importlib.metadata import version

        return version("ompl")
    except Exception:
        return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("map", help="an rrtrace map (any robot)")
    ap.add_argument("--planner", default="RRTConnect", choices=sorted(PLANNERS))
    ap.add_argument("--seed", type=int, default=1, help="OMPL's global seed (ompl.util.RNG.setSeed)")
    ap.add_argument("--range", type=float, default=0.5, help="the planner's range (step)")
    ap.add_argument("--goal-bias", type=float, default=0.05, help="RRT and RRTstar's goal bias")
    ap.add_argument("--max-iter", type=int, default=5000, help="iterations (termination-condition calls)")
    ap.add_argument("--checker", choices=["python", "rrtrace"], default=None,
                    help="who checks collisions (default: python for a point robot, else rrtrace)")
    ap.add_argument("--rrtrace", default="rrtrace", help="the rrtrace binary, for `rrtrace check`")
    args = ap.parse_args()

    ou.RNG.setSeed(args.seed)  # before anything draws: OMPL seeds every RNG from this one
    if hasattr(ou, "setLogLevel"):
        ou.setLogLevel(ou.LOG_WARN)
    with open(args.map, "rb") as f:
        source = f.read().decode("utf-8")
    world = tomllib.loads(source)
    robot = Robot(world, args.map)
    lo, hi = world["bounds"]["min"], world["bounds"]["max"]
    start, goal, tol = world["start"], world["goal"], world.get("goal_tolerance", 0.5)  # rrtrace's default
    checker_name = args.checker or ("python" if robot.kind == "point" else "rrtrace")
    if checker_name == "python":
        if robot.kind != "point":
            sys.exit(f"{args.map}: a {robot.kind} robot needs --checker rrtrace")
        checker = PythonChecker([Obstacle(k, o, args.map) for k, o in enumerate(world.get("obstacles", []))], lo, hi)
    else:
        checker = RrtraceChecker(args.rrtrace, args.map)

    space = robot.space
    si = ob.SpaceInformation(space)
    rec = None  # set below; the checkers need it

    def is_valid(s):
        q = robot.coords(s)
        valid = si.satisfiesBounds(s) and checker.state(q)
        rec.stats["state_checks"] += 1
        rec.dirty |= valid
        rec.emit("state_checked", iteration=rec.iteration, state=list(q), valid=valid)
        return valid

    class ExactMotionValidator(ob.MotionValidator):
        """The exact segment test (OMPL's default samples the segment at a resolution)."""

        def checkMotion(self, a, b, *rest):
            p, q = robot.coords(a), robot.coords(b)
            hit, contact = checker.motion(p, q)
            valid = hit is None and contact is None
            rec.stats["motion_checks"] += 1
            rec.emit("motion_checked", iteration=rec.iteration, **{"from": list(p)}, to=list(q), valid=valid,
                     obstacle=hit)
            if valid:
                rec.dirty = True
                return True
            # The tree node the motion left from (RRTConnect's goal tree checks new -> node).
            node, to = rec.node_at(p), q
            if node is None and rec.node_at(q) is not None:
                node, to = rec.node_at(q), p
            if node is None and rec.dirty:
                rec.snapshot()
                node = rec.node_at(p)
            if node is None:
                rec.stats["unattributed"] += 1
                return False
            rec.stats["rejections"] += 1
            fields = {"iteration": rec.iteration, "from": node, "to": list(to), "obstacle": hit, "contact": contact}
            if rec.tree[node]:
                fields["tree"] = rec.tree[node]
            rec.emit("edge_rejected", **fields)
            return False

    si.setStateValidityChecker(is_valid)
    validator = ExactMotionValidator(si)
    si.setMotionValidator(validator)
    si.setup()
    pdef = ob.ProblemDefinition(si)
    s, g = space.allocState(), space.allocState()
    robot.set(s, start)
    robot.set(g, goal)
    pdef.setStartAndGoalStates(s, g, tol)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    planner = PLANNERS[args.planner](si)
    planner.setRange(args.range)
    if hasattr(planner, "setGoalBias"):
        planner.setGoalBias(args.goal_bias)
    planner.setProblemDefinition(pdef)
    planner.setup()

    name = "ompl_" + args.planner.lower()
    params = {"range": args.range, "max_iter": args.max_iter, "goal_tolerance": tol,
              "motion_validator": "exact segment" if checker_name == "python" else "rrtrace check (certified)",
              "ompl_package": ompl_version()}
    if hasattr(planner, "setGoalBias"):
        params["goal_bias"] = args.goal_bias
    rec = Recorder(sys.stdout, planner, si, robot)
    header = {"planner": name, "space": robot.name, "rng": "ompl", "seed": args.seed, "params": params,
              "map_source": source, "command_line": sys.argv}
    if robot.info:
        header["space_info"] = robot.info
    rec.emit("header", **header)
    rec.emit("run_started", iteration=0, planner=name, space=robot.name, rng="ompl", seed=args.seed,
             params=params, start=start, goal=goal)

    def terminate():
        """Called by the planner once per iteration: snapshot what the last one did."""
        if rec.dirty:
            rec.snapshot()
        if rec.iteration >= args.max_iter:
            return True
        rec.iteration += 1
        return False

    status = planner.solve(ob.PlannerTerminationCondition(terminate))
    rec.snapshot()
    solved = pdef.hasExactSolution()
    path_states, length = [], None
    if solved:
        path = pdef.getSolutionPath()
        path_states = [list(robot.coords(path.getState(k))) for k in range(path.getStateCount())]
        length = path.length()
        end = rec.node_at(tuple(path_states[-1]))
        if end is not None:
            rec.emit("goal_reached", iteration=rec.iteration, node=end, cost=length)
    rec.emit("finished", iteration=rec.iteration, outcome="solved" if solved else "iteration_budget",
             nodes=len(rec.states), path=path_states, path_length=length)
    sys.stdout.flush()
    if rec.stats["vertices"] != len(rec.states):
        print(f"record_ompl: OMPL's PlannerData has {rec.stats['vertices']} vertices, the recording "
              f"{len(rec.states)} nodes (vertices at equal coordinates in one tree are one node)", file=sys.stderr)
    stats = ", ".join(f"{k} {v}" for k, v in rec.stats.items())
    print(f"record_ompl: {args.planner} seed {args.seed}: {status}, {rec.iteration} iterations, "
          f"{len(rec.states)} nodes, {stats}", file=sys.stderr)


if __name__ == "__main__":
    main()
