#!/usr/bin/env bash
# Regenerates the pictures in docs/ from the golden recordings and bench/sweep runs.
# Usage: docs/make-pictures.sh   (from the repository root, after `cargo build --release`)
set -euo pipefail
r=./target/release/rrtrace
$r render recordings/tutorial.mcap --iter 100 --voronoi --width 600 --out docs/tutorial_iter100_voronoi.png
$r animate recordings/tutorial.mcap --every 5 --width 320 --out docs/tutorial_growth.gif
$r render recordings/tutorial_rrt_connect.mcap --width 600 --out docs/tutorial_rrt_connect.png
$r render recordings/tutorial_informed_rrt_star.mcap --width 600 --out docs/tutorial_informed_rrt_star.png
$r plan --map maps/corridor.toml --seed 0 --explore --max-iter 3000 --mcap target/corridor_explore.mcap > /dev/null
$r render target/corridor_explore.mcap --heatmap rejections --layers world,legend --width 600 --out docs/corridor_rejections.png
$r sweep --planners rrt,rrt-connect --seeds 0..50 --plot docs/sweep.svg
$r bench --map maps/tutorial.toml --planners rrt-star,informed-rrt-star --max-iter 3000 --seeds 0..20 \
  --cost-curve docs/informed_vs_rrt_star.svg --target-cost 13.6
# OMPL's RRTConnect and RRTstar, recorded from outside (the committed streams of tests/golden/ompl).
for p in rrtconnect rrtstar; do
  $r record --events tests/golden/ompl/tutorial_$p.jsonl --mcap target/ompl_$p.mcap > /dev/null
  $r render target/ompl_$p.mcap --width 600 --out docs/ompl_tutorial_$p.png
done
# The car: kinodynamic RRT with the Reeds-Shepp metric, edges drawn as their trajectories.
$r plan --map maps/car_parking.toml --planner kino-rrt --metric reeds-shepp --seed 0 --mcap target/car_parking.mcap > /dev/null
$r render target/car_parking.mcap --width 600 --out docs/car_parking.png --speed-plot docs/car_parking_speed.png
$r plan --map maps/car_uturn.toml --planner kino-rrt --metric reeds-shepp --seed 0 --max-iter 10000 --mcap target/car_uturn.mcap > /dev/null
$r render target/car_uturn.mcap --width 900 --out docs/car_uturn.png
# Real maps: a ROS map_server map and a MovingAI map (maps/real/), RRT on each.
$r plan --map maps/real/warehouse.yaml --start -0.5,5.0 --goal 7.75,1.5 --seed 0 --max-iter 20000 --mcap target/warehouse.mcap > /dev/null
$r render target/warehouse.mcap --width 700 --out docs/warehouse_rrt.png
$r plan --map maps/real/maze.map --start 1.5,62.5 --goal 60.5,1.5 --step 2 --seed 0 --max-iter 40000 --mcap target/maze.mcap > /dev/null
$r render target/maze.mcap --width 600 --out docs/maze_rrt.png
$r sweep --planners rrt,prm --samplers uniform,bridge,gaussian --widths 1,0.5,0.3,0.2,0.15,0.1,0.07 --seeds 0..20 --plot docs/sampler_sweep.svg
# Smoothing with time parameterisation: the timed path on the map and its limits over time.
$r plan --map maps/cluttered.toml --seed 2 --max-iter 20000 --v-max 2,1 --a-max 1,0.5 --mcap target/timed.mcap > /dev/null
$r render target/timed.mcap --width 600 --out docs/timed_cluttered.png --trajectory-plot docs/timed_cluttered_limits.png
# Why some seeds fail: 40 seeds of plain RRT through the slot, failing against succeeding.
rm -rf target/slot && $r bench --map maps/slot.toml --seeds 0..40 --record target/slot > /dev/null 2>&1
$r compare target/slot --rect 4.86,4,5.14,6 --picture docs/slot_compare.png > /dev/null
