#!/usr/bin/env bash
# Builds the OMPL side-by-side harnesses against Debian's libompl-dev (not run by CI):
#   apt-get install -y libompl-dev g++ pkg-config
#   bash benches/ompl/build.sh
#   target/ompl/rrt_bench 20000 200000 1400000     # the point robot, bench --perf
#   target/ompl/chain_bench 7 RRT 0 60             # the kinematic chain, bench --perf --arm
set -euo pipefail
cd "$(dirname "$0")/../.."
mkdir -p target/ompl
# Debian 12's ompl.pc names Boost libraries by paths it does not install: take only its
# include directories and link libompl directly.
inc=$(ls -d /usr/include/ompl-* | head -1)
for harness in rrt_bench chain_bench; do
  g++ -O2 -std=c++17 -I"$inc" -I/usr/include/eigen3 "benches/ompl/$harness.cpp" -o "target/ompl/$harness" -lompl
  echo "built target/ompl/$harness"
done
