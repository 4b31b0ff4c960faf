// OMPL's geometric RRT on the tutorial map, for the side-by-side in `rrtrace bench --perf`.
//
// The same problem as `rrtrace plan --map maps/tutorial.toml --explore`: a point in
// [0, 10]^2 among the tutorial's four circles, range 0.5, goal bias 0.05, an exact
// segment-circle motion validator, and a goal no valid state satisfies (so the tree keeps growing
// until the iteration budget, as --explore does). Built by benches/ompl/build.sh against
// Debian's libompl-dev; not part of CI.
//
// Usage: rrt_bench ITERATIONS [ITERATIONS...]   -> one line per size: iterations nodes seconds

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/MotionValidator.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/util/Console.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

namespace ob = ompl::base;
namespace og = ompl::geometric;

struct Circle {
    double x, y, r;
};
static const Circle kCircles[] = {{3.0, 3.0, 1.5}, {6.5, 6.0, 1.8}, {3.0, 7.5, 1.2}, {7.5, 2.5, 1.2}};

static bool point_free(double x, double y) {
    for (const auto &c : kCircles) {
        double dx = x - c.x, dy = y - c.y;
        if (dx * dx + dy * dy <= c.r * c.r) return false;
    }
    return true;
}

// Exact: the segment's closest point to each centre.
static bool segment_free(double ax, double ay, double bx, double by) {
    for (const auto &c : kCircles) {
        double dx = bx - ax, dy = by - ay;
        double len2 = dx * dx + dy * dy;
        double t = len2 > 0 ? ((c.x - ax) * dx + (c.y - ay) * dy) / len2 : 0.0;
        t = t < 0 ? 0 : (t > 1 ? 1 : t);
        double px = ax + t * dx - c.x, py = ay + t * dy - c.y;
        if (px * px + py * py <= c.r * c.r) return false;
    }
    return true;
}

class ExactMotionValidator : public ob::MotionValidator {
public:
    explicit ExactMotionValidator(const ob::SpaceInformationPtr &si) : ob::MotionValidator(si) {}
    bool checkMotion(const ob::State *s1, const ob::State *s2) const override {
        auto *a = s1->as<ob::RealVectorStateSpace::StateType>();
        auto *b = s2->as<ob::RealVectorStateSpace::StateType>();
        bool ok = segment_free(a->values[0], a->values[1], b->values[0], b->values[1]);
        if (ok) valid_++; else invalid_++;
        return ok;
    }
    bool checkMotion(const ob::State *s1, const ob::State *s2, std::pair<ob::State *, double> &last) const override {
        last.second = 0.0;
        return checkMotion(s1, s2);
    }
};

// RRT with its tree size visible, so the budget can count iterations as nodes grow.
class CountingRRT : public og::RRT {
public:
    using og::RRT::RRT;
    std::size_t nodes() const { return nn_ ? nn_->size() : 0; }
};

int main(int argc, char **argv) {
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s ITERATIONS [ITERATIONS...]\n", argv[0]);
        return 2;
    }
    for (int i = 1; i < argc; ++i) {
        long iterations = std::atol(argv[i]);
        auto space = std::make_shared<ob::RealVectorStateSpace>(2);
        space->setBounds(0.0, 10.0);
        auto si = std::make_shared<ob::SpaceInformation>(space);
        si->setStateValidityChecker([](const ob::State *s) {
            auto *v = s->as<ob::RealVectorStateSpace::StateType>();
            return point_free(v->values[0], v->values[1]);
        });
        si->setMotionValidator(std::make_shared<ExactMotionValidator>(si));
        si->setup();
        ob::ScopedState<> start(space);
        start[0] = 0.5;
        start[1] = 0.5;
        auto pdef = std::make_shared<ob::ProblemDefinition>(si);
        pdef->addStartState(start);
        // The goal: the centre of a circle, tolerance 0. Goal-biased samples pull the tree
        // towards it (RRT biases only towards a sampleable goal), but no valid node reaches it.
        ob::ScopedState<> goal(space);
        goal[0] = 6.5;
        goal[1] = 6.0;
        pdef->setGoalState(goal, 0.0);
        auto rrt = std::make_shared<CountingRRT>(si);
        rrt->setRange(0.5);
        rrt->setGoalBias(0.05);
        rrt->setProblemDefinition(pdef);
        rrt->setup();
        // One loop of RRT::solve per iteration: count them with the termination condition.
        long calls = 0;
        ob::PlannerTerminationCondition ptc([&] { return ++calls > iterations; });
        auto t0 = std::chrono::steady_clock::now();
        rrt->solve(ptc);
        double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::printf("%ld %zu %.4f\n", iterations, rrt->nodes(), s);
        std::fflush(stdout);
    }
    return 0;
}
