"""Reference values for the car's cost-to-go metrics: OMPL's Reeds-Shepp and Dubins distances
for 300 random pose pairs (the first 100 close together), turning radius 2.

Regenerate (needs `pip install ompl==2.0.1`):
    python integrations/ompl/car_metric_reference.py > tests/golden/car/ompl_car_metrics.json
crates/rrtrace-core/src/space/car.rs checks `reeds_shepp_length` and the Dubins metric against the file.
"""
import json, random, math
from ompl import base as ob
rho = 2.0
rs = ob.ReedsSheppStateSpace(rho)
du = ob.DubinsStateSpace(rho)
def st(space, x, y, t):
    s = space.allocState()
    s.setX(x); s.setY(y); s.setYaw(t)
    return s
random.seed(7)
rows = []
for i in range(300):
    a = [random.uniform(-10,10), random.uniform(-10,10), random.uniform(-math.pi, math.pi)]
    b = [random.uniform(-10,10), random.uniform(-10,10), random.uniform(-math.pi, math.pi)]
    if i < 100:  # near pairs
        b = [a[0]+random.uniform(-3,3), a[1]+random.uniform(-3,3), random.uniform(-math.pi, math.pi)]
    r = rs.distance(st(rs,*a), st(rs,*b))
    d = du.distance(st(du,*a), st(du,*b))
    rows.append({"a": a, "b": b, "reeds_shepp": r, "dubins": d})
print(json.dumps({"rho": rho, "generator": "OMPL 2.0.1 ReedsSheppStateSpace / DubinsStateSpace distance, random.seed(7)", "pairs": rows}))
