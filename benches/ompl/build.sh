#!/usr/bin/env bash
# Builds the OMPL side-by-side harness against Debian's libompl-dev (not run by CI):
#   apt-get install -y libompl-dev g++ pkg-config
#   bash benches/ompl/build.sh && target/ompl/rrt_bench 20000 200000 1400000
set -euo pipefail
cd "$(dirname "$0")/../.."
mkdir -p target/ompl
# Debian 12's ompl.pc names Boost libraries by paths it does not install: take only its
# include directories and link libompl directly.
inc=$(ls -d /usr/include/ompl-* | head -1)
g++ -O2 -std=c++17 -I"$inc" -I/usr/include/eigen3 benches/ompl/rrt_bench.cpp -o target/ompl/rrt_bench -lompl
echo "built target/ompl/rrt_bench"
