// One Levenberg-Marquardt loop for every fit in core/ (edges, thin bars, the station's joint
// calibration): the problem supplies its normal equations at the current point and the cost at a
// proposed one; the loop damps, solves, accepts or rejects, adapts the damping and stops.
// Fixed-size normal equations (N parameters): the loop itself allocates nothing.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>

namespace hotgauge::lm {

template <int N>
using Vector = Eigen::Matrix<double, N, 1>;
template <int N>
using Matrix = Eigen::Matrix<double, N, N>;

struct Settings {
    int maxIterations = 30;
    int triesPerIteration = 8;  // damping raised at most this often before an iteration gives up
    double lambdaStart = 1e-3;
    double lambdaDown = 0.3;  // factor after an accepted step
    double lambdaUp = 10.0;   // factor after a rejected or infeasible one
    double lambdaMin = 1e-7;
    double diagonalFloor = 0.0;  // added to the damped diagonal: a flat direction stays solvable
};

// The damped step: (H with its diagonal times 1 + lambda, plus the floor) d = g.
template <int N>
Vector<N> dampedStep(const Matrix<N>& H, const Vector<N>& g, double lambda, double floor) {
    Matrix<N> Hd = H;
    for (int j = 0; j < N; ++j) Hd(j, j) = Hd(j, j) * (1.0 + lambda) + floor;
    return Hd.ldlt().solve(g);
}

// Minimises the problem's cost from its current point, whose cost is `cost`; returns the final
// cost. The problem (duck-typed, N its size):
//   void normalEquations(Matrix<N>& H, Vector<N>& g);  at the current point; the step d solves
//                                             the damped (H) d = g
//   bool propose(const Vector<N>& d, double& cost);    the point one step d away (clamped as the
//                                             problem wants), its cost; false if infeasible
//   void accept();                            the proposed point becomes the current one
//   bool converged(const Vector<N>& d, double gain, double cost) const;  after an accepted step
template <int N, class Problem>
double minimise(Problem& problem, double cost, const Settings& s) {
    double lambda = s.lambdaStart;
    Matrix<N> H;
    Vector<N> g;
    for (int it = 0; it < s.maxIterations; ++it) {
        problem.normalEquations(H, g);
        bool improved = false;
        bool done = false;
        for (int tries = 0; tries < s.triesPerIteration && !improved; ++tries) {
            const Vector<N> d = dampedStep<N>(H, g, lambda, s.diagonalFloor);
            double next = 0.0;
            if (!problem.propose(d, next) || !(next < cost)) {
                lambda *= s.lambdaUp;
                continue;
            }
            const double gain = cost - next;
            problem.accept();
            cost = next;
            lambda = std::max(lambda * s.lambdaDown, s.lambdaMin);
            improved = true;
            done = problem.converged(d, gain, cost);
        }
        if (!improved || done) break;
    }
    return cost;
}

}  // namespace hotgauge::lm
