// OMPL's kinematic-chain benchmark (demos/KinematicChain.h: the "horn" environment), for the
// side-by-side in `rrtrace bench --perf --arm`. Rebuilt from the demo, which Debian's
// libompl-dev does not ship: the same space (n joints in [-pi, pi), each wrapping the shorter
// way), the demo's workspace distance, its segment-intersection validity check (self-intersection
// included), the horn from createHornEnvironment(n, ln(n)/n), the demo's start and goal, and
// OMPL's defaults everywhere else (the planner's range, goal bias 0.05, the discrete motion
// validator at 1 % of the space's extent). Built by benches/ompl/build.sh; not part of CI.
//
// Usage: chain_bench LINKS PLANNER SEED TIME_LIMIT_S
//   PLANNER is RRT or RRTConnect. Prints one line:
//   links planner seed solved(0|1) seconds states_checked motions_checked range resolution

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace ob = ompl::base;
namespace og = ompl::geometric;

struct Segment {
    double x0, y0, x1, y1;
};
using Environment = std::vector<Segment>;

class KinematicChainSpace : public ob::RealVectorStateSpace {
public:
    KinematicChainSpace(unsigned int numLinks, double linkLength)
        : ob::RealVectorStateSpace(numLinks), linkLength_(linkLength) {
        ob::RealVectorBounds bounds(numLinks);
        bounds.setLow(-M_PI);
        bounds.setHigh(M_PI);
        setBounds(bounds);
    }
    double distance(const ob::State *state1, const ob::State *state2) const override {
        const auto *a = state1->as<StateType>();
        const auto *b = state2->as<StateType>();
        double theta1 = 0., theta2 = 0., dx = 0., dy = 0., dist = 0.;
        for (unsigned int i = 0; i < dimension_; ++i) {
            theta1 += a->values[i];
            theta2 += b->values[i];
            dx += cos(theta1) - cos(theta2);
            dy += sin(theta1) - sin(theta2);
            dist += sqrt(dx * dx + dy * dy);
        }
        return dist * linkLength_;
    }
    void enforceBounds(ob::State *state) const override {
        auto *s = state->as<StateType>();
        for (unsigned int i = 0; i < dimension_; ++i) {
            double v = fmod(s->values[i], 2.0 * M_PI);
            if (v < -M_PI) v += 2.0 * M_PI;
            else if (v >= M_PI) v -= 2.0 * M_PI;
            s->values[i] = v;
        }
    }
    bool equalStates(const ob::State *state1, const ob::State *state2) const override {
        const auto *a = state1->as<StateType>();
        const auto *b = state2->as<StateType>();
        for (unsigned int i = 0; i < dimension_; ++i)
            if (fabs(a->values[i] - b->values[i]) >= std::numeric_limits<double>::epsilon() * 2.0) return false;
        return true;
    }
    void interpolate(const ob::State *from, const ob::State *to, const double t, ob::State *state) const override {
        const auto *f = from->as<StateType>();
        const auto *g = to->as<StateType>();
        auto *s = state->as<StateType>();
        for (unsigned int i = 0; i < dimension_; ++i) {
            double diff = g->values[i] - f->values[i];
            if (fabs(diff) <= M_PI) {
                s->values[i] = f->values[i] + diff * t;
            } else {
                diff = diff > 0.0 ? 2.0 * M_PI - diff : -2.0 * M_PI - diff;
                s->values[i] = f->values[i] - diff * t;
                if (s->values[i] > M_PI) s->values[i] -= 2.0 * M_PI;
                else if (s->values[i] < -M_PI) s->values[i] += 2.0 * M_PI;
            }
        }
    }
    double linkLength() const { return linkLength_; }

private:
    double linkLength_;
};

// The demo's test, float epsilons and all.
static bool intersects(const Segment &s0, const Segment &s1) {
    double s10_x = s0.x1 - s0.x0, s10_y = s0.y1 - s0.y0;
    double s32_x = s1.x1 - s1.x0, s32_y = s1.y1 - s1.y0;
    double denom = s10_x * s32_y - s32_x * s10_y;
    if (fabs(denom) < std::numeric_limits<double>::epsilon()) return false;
    bool denomPositive = denom > 0;
    double s02_x = s0.x0 - s1.x0, s02_y = s0.y0 - s1.y0;
    double s_numer = s10_x * s02_y - s10_y * s02_x;
    if ((s_numer < std::numeric_limits<float>::epsilon()) == denomPositive) return false;
    double t_numer = s32_x * s02_y - s32_y * s02_x;
    if ((t_numer < std::numeric_limits<float>::epsilon()) == denomPositive) return false;
    if (((s_numer - denom > -std::numeric_limits<float>::epsilon()) == denomPositive) ||
        ((t_numer - denom > std::numeric_limits<float>::epsilon()) == denomPositive))
        return false;
    return true;
}

static Environment horn(unsigned int d, double eps) {
    Environment env;
    double w = 1. / (double)d;
    const double y0s[2] = {-eps, eps};
    const double scales[2] = {w * (1. + M_PI * eps), w * (1. - M_PI * eps)};
    for (int side = 0; side < 2; ++side) {
        double x = w, y = y0s[side], theta = 0.;
        for (unsigned int i = 0; i < d - 1; ++i) {
            theta += M_PI / (double)d;
            double xN = x + cos(theta) * scales[side], yN = y + sin(theta) * scales[side];
            env.push_back({x, y, xN, yN});
            x = xN;
            y = yN;
        }
    }
    return env;
}

int main(int argc, char **argv) {
    if (argc != 5) {
        std::fprintf(stderr, "usage: %s LINKS RRT|RRTConnect SEED TIME_LIMIT_S\n", argv[0]);
        return 2;
    }
    const unsigned int n = std::atoi(argv[1]);
    const std::string planner = argv[2];
    const unsigned long seed = std::strtoul(argv[3], nullptr, 10);
    const double limit = std::atof(argv[4]);
    if (n < 2 || limit <= 0 || (planner != "RRT" && planner != "RRTConnect")) {
        std::fprintf(stderr, "chain_bench: bad arguments\n");
        return 2;
    }
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    ompl::RNG::setSeed(seed + 1);  // OMPL refuses a seed of 0
    const Environment env = horn(n, log((double)n) / (double)n);
    auto chain = std::make_shared<KinematicChainSpace>(n, 1. / (double)n);
    og::SimpleSetup ss(chain);
    long states = 0;
    ss.setStateValidityChecker([&](const ob::State *state) {
        ++states;
        const auto *s = state->as<KinematicChainSpace::StateType>();
        const double len = chain->linkLength();
        Environment links;
        links.reserve(n + 1);
        double theta = 0., x = 0., y = 0.;
        for (unsigned int i = 0; i < n; ++i) {
            theta += s->values[i];
            double xN = x + cos(theta) * len, yN = y + sin(theta) * len;
            links.push_back({x, y, xN, yN});
            x = xN;
            y = yN;
        }
        links.push_back({x, y, x + cos(theta) * 0.001, y + sin(theta) * 0.001});
        for (std::size_t i = 0; i < links.size(); ++i)
            for (std::size_t j = i + 1; j < links.size(); ++j)
                if (intersects(links[i], links[j])) return false;
        for (const auto &l : links)
            for (const auto &e : env)
                if (intersects(l, e)) return false;
        return true;
    });
    ob::ScopedState<> start(chain), goal(chain);
    std::vector<double> startVec(n, M_PI / (double)n), goalVec(n, 0.);
    startVec[0] = 0.;
    goalVec[0] = M_PI - .001;
    chain->setup();
    chain->copyFromReals(start.get(), startVec);
    chain->copyFromReals(goal.get(), goalVec);
    ss.setStartAndGoalStates(start, goal);
    double range = 0;
    if (planner == "RRT") {
        auto p = std::make_shared<og::RRT>(ss.getSpaceInformation());
        ss.setPlanner(p);
        ss.setup();
        range = p->getRange();
    } else {
        auto p = std::make_shared<og::RRTConnect>(ss.getSpaceInformation());
        ss.setPlanner(p);
        ss.setup();
        range = p->getRange();
    }
    const double resolution = chain->getLongestValidSegmentLength();
    states = 0;
    auto t0 = std::chrono::steady_clock::now();
    ob::PlannerStatus status = ss.solve(limit);
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    bool solved = status == ob::PlannerStatus::EXACT_SOLUTION;
    std::printf("%u %s %lu %d %.6f %ld %u %.6f %.6f\n", n, planner.c_str(), seed, solved ? 1 : 0, s, states,
                ss.getSpaceInformation()->getMotionValidator()->getValidMotionCount() +
                    ss.getSpaceInformation()->getMotionValidator()->getInvalidMotionCount(),
                range, resolution);
    return 0;
}
