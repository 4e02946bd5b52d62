// Edge profile model (blurred, pixel-integrated step + limb-darkened sqrt rise) and its fit.
#include "core/measure/edge_model.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/levenberg_marquardt.h"

namespace hotgauge::measure {

namespace {

constexpr double kInvSqrt2Pi = 0.39894228040143267794;

double phi(double z) { return kInvSqrt2Pi * std::exp(-0.5 * z * z); }
double Phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// phi, Phi and Phi1 (the antiderivative of Phi) by cubic Hermite interpolation of a table: each
// is the derivative of the next, so the interpolant uses exact slopes (error ~1e-10), and the fits
// spend no time in erfc/exp (they were most of it).
class NormalTable {
  public:
    static constexpr double kZMax = 10.0;
    static constexpr int kPerUnit = 64;

    static const NormalTable& get() {
        static const NormalTable t;
        return t;
    }

    // out: phi, Phi, Phi1 at z
    void eval(double z, double& ph, double& Ph, double& Ph1) const {
        if (z <= -kZMax) {
            ph = Ph = Ph1 = 0.0;
            return;
        }
        if (z >= kZMax) {
            ph = 0.0, Ph = 1.0, Ph1 = z;
            return;
        }
        const double pos = (z + kZMax) * kPerUnit;
        const int i = std::min(static_cast<int>(pos), n_ - 2);
        const double t = pos - i, t2 = t * t, t3 = t2 * t;
        const double h00 = 2 * t3 - 3 * t2 + 1, h10 = (t3 - 2 * t2 + t) * kH, h01 = 3 * t2 - 2 * t3,
                     h11 = (t3 - t2) * kH;
        const Node& a = nodes_[static_cast<size_t>(i)];
        const Node& b = nodes_[static_cast<size_t>(i) + 1];
        ph = h00 * a.ph + h10 * a.dph + h01 * b.ph + h11 * b.dph;
        Ph = h00 * a.Ph + h10 * a.ph + h01 * b.Ph + h11 * b.ph;
        Ph1 = h00 * a.Ph1 + h10 * a.Ph + h01 * b.Ph1 + h11 * b.Ph;
    }

  private:
    static constexpr double kH = 1.0 / kPerUnit;
    struct Node {
        double ph, dph, Ph, Ph1;
    };
    NormalTable() {
        n_ = static_cast<int>(2 * kZMax * kPerUnit) + 1;
        nodes_.resize(static_cast<size_t>(n_));
        for (int i = 0; i < n_; ++i) {
            const double z = -kZMax + i * kH;
            Node& nd = nodes_[static_cast<size_t>(i)];
            nd.ph = phi(z);
            nd.dph = -z * nd.ph;
            nd.Ph = Phi(z);
            nd.Ph1 = z * nd.Ph + nd.ph;
        }
    }
    int n_ = 0;
    std::vector<Node> nodes_;
};

// Tables of the blurred power functions of the edge model, in units of sigma:
//   P_j(z) = integral_0^inf w^(j + 1/2) phi(z - w) dw   (j = 0..3)
// and their antiderivatives Q_j (zero far outside the bar). Built once.
constexpr int kPowers = 4;
// sqrt(t (D - t)) / sqrt(D) = sqrt(t) (1 - t/D)^(1/2) = sum_j kSeries[j] t^(j + 1/2) / D^j + O((t/D)^4):
// accurate to 0.1 % up to the bar's centre line (t = D/2).
constexpr double kSeries[kPowers] = {1.0, -0.5, -0.125, -0.0625};

class PowerTables {
  public:
    static constexpr double kZMin = -10.0;
    static constexpr double kZMax = 64.0;
    static constexpr double kStep = 1.0 / 256.0;

    static const PowerTables& get() {
        static const PowerTables t;
        return t;
    }

    // p[j] = P_j(z), q[j] = Q_j(z)
    void eval(double z, double* p, double* q) const {
        if (z <= kZMin) {
            for (int j = 0; j < kPowers; ++j) p[j] = q[j] = 0.0;
            return;
        }
        const double pos = (std::min(z, kZMax) - kZMin) / kStep;
        const size_t i = std::min(static_cast<size_t>(pos), n_ - 2);
        const double f = pos - static_cast<double>(i);
        for (int j = 0; j < kPowers; ++j) {
            p[j] = p_[j][i] + f * (p_[j][i + 1] - p_[j][i]);
            q[j] = q_[j][i] + f * (q_[j][i + 1] - q_[j][i]);
            if (z > kZMax) q[j] += p[j] * (z - kZMax);  // beyond the table (never reached by fits)
        }
    }

  private:
    PowerTables() {
        n_ = static_cast<size_t>((kZMax - kZMin) / kStep) + 1;
        for (int j = 0; j < kPowers; ++j) {
            p_[j].resize(n_);
            q_[j].resize(n_);
        }
        for (size_t i = 0; i < n_; ++i) {
            const double z = kZMin + kStep * static_cast<double>(i);
            // Substituting w = u^2 removes the sqrt singularity: integrand 2 u^(2j+2) phi(z - u^2).
            const double uLo = std::sqrt(std::max(0.0, z - 9.0));
            const double uHi = std::sqrt(std::max(0.0, z + 9.0));
            const int m = 600;  // even, Simpson
            const double h = (uHi - uLo) / m;
            double acc[kPowers] = {0, 0, 0, 0};
            for (int k = 0; k <= m; ++k) {
                const double u = uLo + h * k;
                const double w = (k == 0 || k == m) ? 1.0 : (k % 2 ? 4.0 : 2.0);
                double term = w * 2.0 * u * u * phi(z - u * u);
                for (int j = 0; j < kPowers; ++j, term *= u * u) acc[j] += term;
            }
            for (int j = 0; j < kPowers; ++j) p_[j][i] = acc[j] * h / 3.0;
        }
        for (int j = 0; j < kPowers; ++j) {
            q_[j][0] = 0.0;
            for (size_t i = 1; i < n_; ++i) q_[j][i] = q_[j][i - 1] + 0.5 * kStep * (p_[j][i] + p_[j][i - 1]);
        }
    }

    size_t n_ = 0;
    std::vector<double> p_[kPowers], q_[kPowers];
};

// Basis functions of the model at one sample: the pixel-averaged blurred step and limb term,
// and their derivatives with respect to t.
struct Basis {
    double step, limb;
    double dStep, dLimb;  // d/dt
    double sStep, sLimb;  // d/dsigma
};

// invD = 1 / bar width (0 = unknown: the plain sqrt(t) rise).
Basis basisAt(double t, double sigma, double invD) {
    const PowerTables& tab = PowerTables::get();
    const double zp = (t + 0.5) / sigma, zm = (t - 0.5) / sigma;
    double pp[kPowers], qp[kPowers], pm[kPowers], qm[kPowers];
    tab.eval(zp, pp, qp);
    tab.eval(zm, pm, qm);
    const NormalTable& nt = NormalTable::get();
    double php, Php, P1p, phm, Phm, P1m;
    nt.eval(zp, php, Php, P1p);
    nt.eval(zm, phm, Phm, P1m);
    Basis b;
    b.step = sigma * (P1p - P1m);
    b.dStep = Php - Phm;
    // d/dsigma of sigma (Phi1(z+) - Phi1(z-)) with dz/dsigma = -z/sigma: Phi1 - z Phi = phi.
    b.sStep = php - phm;
    b.limb = b.dLimb = b.sLimb = 0.0;
    // Term j in t: sigma^(j+1/2) P_j(t/sigma) after blurring; its pixel average is
    // sigma^(j+3/2) (Q_j(z+) - Q_j(z-)), whose t-derivative is sigma^(j+1/2) (P_j(z+) - P_j(z-)).
    double sPow = std::sqrt(sigma);  // sigma^(j + 1/2)
    double dPow = 1.0;               // D^-j
    for (int j = 0; j < kPowers; ++j) {
        const double c = kSeries[j] * dPow;
        b.limb += c * sPow * sigma * (qp[j] - qm[j]);
        b.dLimb += c * sPow * (pp[j] - pm[j]);
        b.sLimb += c * sPow * ((j + 1.5) * (qp[j] - qm[j]) - (zp * pp[j] - zm * pm[j]));
        sPow *= sigma;
        dPow *= invD;
        if (invD == 0.0) break;
    }
    return b;
}

struct Params {
    double e, sigma, b0, b1, a, k;
};

double modelAt(double x, const Params& p, int side, double invD, Basis* basisOut = nullptr) {
    const Basis b = basisAt(side * (x - p.e), p.sigma, invD);
    if (basisOut) *basisOut = b;
    return p.b0 + p.b1 * (x - p.e) + p.a * b.step + p.k * b.limb;
}

}  // namespace

double edgeModelValue(double x, double edgePx, int barSide, double sigmaPx, double b0, double b1, double a,
                      double k, double barWidthPx) {
    const double invD = barWidthPx > 0 ? 1.0 / barWidthPx : 0.0;
    return modelAt(x, Params{edgePx, sigmaPx, b0, b1, a, k}, barSide, invD);
}

namespace {

// What censored sample i says: the blurred radiance there is at least its floor (the clip level
// when the caller gave none, or gave one above the clip).
double censoredFloor(std::span<const float> floors, size_t i, double clip) {
    return i < floors.size() && std::isfinite(floors[i]) ? std::min<double>(floors[i], clip) : clip;
}

// One edge's samples, read in place (no copies: a pair fits a few hundred edges): the unclipped
// ones in order, then the clipped (censored) ones, each at x = x0 + i * pitch. A censored
// sample's value is the level the model must reach there: its floor, or the clip level.
struct EdgeSamples {
    std::span<const float> samples;
    std::span<const float> floors;  // empty: every censored sample at the clip level
    double x0 = 0.0, pitch = 1.0, clip = 1e300;

    template <class Body>
    void each(bool clipped, Body&& body) const {
        for (size_t i = 0; i < samples.size(); ++i) {
            const double v = samples[i];
            if (!std::isfinite(v) || (v >= clip) != clipped) continue;
            body(x0 + pitch * static_cast<double>(i), clipped ? censoredFloor(floors, i, clip) : v);
        }
    }
};

// The edge model's fit as a Levenberg-Marquardt problem over (e, b0, b1, a, k[, sigma]): N = 6
// fits the blur, N = 5 keeps it. A clipped sample still says something: the blurred radiance
// there reached its floor (the clip level for one pixel). Without that one-sided term the fit may lower the
// step and push the edge outwards, since nothing above the ramp's last unclipped sample holds the model up
// (docs/physics.md, "Blur, pixel, clip").
template <int N>
struct EdgeProblem {
    const EdgeSamples& in;
    int side;
    double invD;
    Params p, candidate{};

    // Linear parameters (b0, b1, a, k) solved exactly for the current (e, sigma).
    void solveLinear() {
        Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
        Eigen::Vector4d r = Eigen::Vector4d::Zero();
        in.each(false, [&](double x, double y) {
            const Basis b = basisAt(side * (x - p.e), p.sigma, invD);
            const Eigen::Vector4d g(1.0, x - p.e, b.step, b.limb);
            A += g * g.transpose();
            r += g * y;
        });
        const Eigen::Vector4d c = A.ldlt().solve(r);
        p.b0 = c[0], p.b1 = c[1], p.a = c[2], p.k = c[3];
    }
    [[nodiscard]] double cost(const Params& q) const {
        double s = 0;
        in.each(false, [&](double x, double y) {
            const double d = modelAt(x, q, side, invD) - y;
            s += d * d;
        });
        in.each(true, [&](double x, double floor) {
            const double d = floor - modelAt(x, q, side, invD);
            if (d > 0) s += d * d;
        });
        return s;
    }
    // With `meat`: also sum r_i^2 J_i J_i^T, for the heteroscedasticity-consistent covariance.
    void normalEquations(lm::Matrix<N>& H, lm::Vector<N>& g, lm::Matrix<N>* meat = nullptr) const {
        H.setZero();
        g.setZero();
        if (meat) meat->setZero();
        auto accumulate = [&](double x, double y, bool censored) {
            Basis b{};
            const double model = modelAt(x, p, side, invD, &b);
            if (censored && model >= y) return;  // above its floor: consistent, no residual, no pull
            const double resid = y - model;
            const double dModel_dt = p.a * b.dStep + p.k * b.dLimb;
            lm::Vector<N> row;
            row[0] = -p.b1 - side * dModel_dt, row[1] = 1.0, row[2] = x - p.e, row[3] = b.step,
            row[4] = b.limb;
            if constexpr (N == 6) row[5] = p.a * b.sStep + p.k * b.sLimb;
            H.noalias() += row * row.transpose();
            g.noalias() += row * resid;
            if (meat) meat->noalias() += (resid * resid) * row * row.transpose();
        };
        in.each(false, [&](double x, double y) { accumulate(x, y, false); });
        in.each(true, [&](double x, double floor) { accumulate(x, floor, true); });
    }
    bool propose(const lm::Vector<N>& d, double& c) {
        candidate = p;
        candidate.e += std::clamp(d[0], -1.0, 1.0);
        candidate.b0 += d[1];
        candidate.b1 += d[2];
        candidate.a += d[3];
        candidate.k += d[4];
        if constexpr (N == 6) candidate.sigma = std::clamp(candidate.sigma + d[5], 0.3, 4.0);
        c = cost(candidate);
        return true;
    }
    void accept() { p = candidate; }
    [[nodiscard]] bool converged(const lm::Vector<N>& d, double gain, double c) const {
        return std::abs(d[0]) < 1e-6 && gain < 1e-12 * (1.0 + c);
    }
};

// The variance of parameter 0 of a least-squares fit at its optimum, heteroscedasticity-consistent:
// H^-1 (sum r_i^2 J_i J_i^T) H^-1 with H = J^T J, times n / (n - N) for the parameters fitted.
// Shot noise grows with the radiance, so the samples on the ramp, which fix the edge, are less
// noisy than the plateau's: the residuals' mean scatter through H^-1 overstated the edge's
// uncertainty (x 1.2 on the default station).
template <int N>
double firstParameterVariance(const lm::Matrix<N>& H, const lm::Matrix<N>& meat, int samples) {
    if (samples <= N) return std::nan("");
    lm::Vector<N> unit = lm::Vector<N>::Zero();
    unit[0] = 1.0;
    const lm::Vector<N> h0 = H.ldlt().solve(unit);
    return h0.dot(meat * h0) * samples / (samples - N);
}

// The fit's parameters; its cost and the edge position's variance into the references.
template <int N>
Params fitEdgeModel(const EdgeSamples& in, int side, double invD, Params start, int maxIterations,
                    int samples, double& cost, double& edgeVariance) {
    EdgeProblem<N> problem{in, side, invD, start};
    problem.solveLinear();
    lm::Settings settings;
    settings.maxIterations = maxIterations;
    cost = lm::minimise<N>(problem, problem.cost(problem.p), settings);
    lm::Matrix<N> H, meat;
    lm::Vector<N> g;
    problem.normalEquations(H, g, &meat);
    edgeVariance = firstParameterVariance<N>(H, meat, samples);
    return problem.p;
}

}  // namespace

EdgeFit fitEdge(std::span<const float> samples, double x0, int barSide, double edgeGuessPx,
                const EdgeFitOptions& options, std::span<const float> censoredFloors) {
    EdgeFit out;
    const int side = barSide >= 0 ? 1 : -1;
    const double invD = options.barWidthPx > 0 ? 1.0 / options.barWidthPx : 0.0;
    const EdgeSamples in{samples, censoredFloors, x0, options.samplePitchPx, options.clipLevel};
    int n = 0;
    double lo = 0.0, hi = 0.0;  // first and last unclipped positions
    in.each(false, [&](double x, double) {
        if (n++ == 0) lo = x;
        hi = x;
    });
    in.each(true, [&](double, double) { ++out.samplesClipped; });
    // Saturation hides the top of the step: sigma and the step height then trade off, so the
    // blur is taken from the caller (the bar's shared blur, bar_profiles.cpp) instead of fitted.
    const bool fitSigma =
        options.fitSigma && !clipHidesBlur(static_cast<std::size_t>(out.samplesClipped), samples.size());
    if (n < (fitSigma ? 6 : 5) + 3) return out;
    const Params start{edgeGuessPx, std::clamp(options.sigmaGuessPx, 0.3, 4.0), 0, 0, 0, 0};
    double c = 0.0, variance = 0.0;
    const Params p = fitSigma ? fitEdgeModel<6>(in, side, invD, start, options.maxIterations, n, c, variance)
                              : fitEdgeModel<5>(in, side, invD, start, options.maxIterations, n, c, variance);
    out.edgePx = p.e;
    out.edgeSigmaPx = std::sqrt(variance);
    out.sigmaPx = p.sigma;
    out.stepLevel = p.a;
    out.limbSlope = p.k;
    out.background = p.b0;
    out.rmsResidual = std::sqrt(c / n);
    out.samplesUsed = n;
    out.ok = std::isfinite(p.e) && p.e > lo && p.e < hi && p.a > 0.0;
    return out;
}

}  // namespace hotgauge::measure

// ---- Thin bar: both edges in one model -------------------------------------------------------------
namespace hotgauge::measure {

namespace {

// Gauss-Legendre nodes and weights on theta in [-pi/2, pi/2], with cos^2 and sin of each node
// folded in: the limb term is r * sum_i w_i cos^2(theta_i) K(x - c - r sin(theta_i)).
class LimbQuadrature {
  public:
    static constexpr int kNodes = 32;

    static const LimbQuadrature& get() {
        static const LimbQuadrature q;
        return q;
    }
    double wcos2[kNodes], sine[kNodes];

  private:
    LimbQuadrature() {
        constexpr double kPi = 3.14159265358979323846;
        for (int i = 0; i < kNodes; ++i) {
            // Newton on the Legendre polynomial P_n from the Chebyshev guess.
            double z = std::cos(kPi * (i + 0.75) / (kNodes + 0.5)), dp = 1.0;
            for (int it = 0; it < 100; ++it) {
                double p0 = 1.0, p1 = z;
                for (int j = 2; j <= kNodes; ++j) {
                    const double p2 = ((2.0 * j - 1.0) * z * p1 - (j - 1.0) * p0) / j;
                    p0 = p1, p1 = p2;
                }
                dp = kNodes * (z * p1 - p0) / (z * z - 1.0);
                const double dz = p1 / dp;
                z -= dz;
                if (std::abs(dz) < 1e-15) break;
            }
            const double w = 2.0 / ((1.0 - z * z) * dp * dp);
            const double theta = 0.5 * kPi * z;
            sine[i] = std::sin(theta);
            wcos2[i] = 0.5 * kPi * w * std::cos(theta) * std::cos(theta);
        }
    }
};

// Basis of the thin-bar model at one sample (u = x - xRef for the background slope): the
// pixel-averaged blurred box and limb term, and their derivatives by e0, e1, sigma.
struct BarBasis {
    double box = 0, limb = 0;
    double dBox[3] = {0, 0, 0}, dLimb[3] = {0, 0, 0};
};

BarBasis barBasisAt(double x, double e0, double e1, double sigma) {
    const NormalTable& nt = NormalTable::get();
    const double inv = 1.0 / sigma;
    BarBasis b;
    // The box: unit steps up at e0 and down at e1, each sigma (Phi1(z+) - Phi1(z-)).
    for (int side = 0; side < 2; ++side) {
        const double u = x - (side == 0 ? e0 : e1);
        double php, Php, P1p, phm, Phm, P1m;
        nt.eval((u + 0.5) * inv, php, Php, P1p);
        nt.eval((u - 0.5) * inv, phm, Phm, P1m);
        const double sgn = side == 0 ? 1.0 : -1.0;
        b.box += sgn * sigma * (P1p - P1m);
        b.dBox[side] = -sgn * (Php - Phm);
        b.dBox[2] += sgn * (php - phm);
    }
    // The limb term: sqrt((y - e0)(e1 - y)) / r through the blur-and-pixel kernel
    // K(v) = Phi((v + 1/2) / sigma) - Phi((v - 1/2) / sigma).
    const LimbQuadrature& q = LimbQuadrature::get();
    const double c = 0.5 * (e0 + e1), r = 0.5 * (e1 - e0);
    double sK = 0, sKd = 0, sKdSin = 0, sKs = 0;
    for (int i = 0; i < LimbQuadrature::kNodes; ++i) {
        const double v = x - c - r * q.sine[i];
        const double zp = (v + 0.5) * inv, zm = (v - 0.5) * inv;
        if (zp < -NormalTable::kZMax || zm > NormalTable::kZMax) continue;  // K and its derivatives vanish
        double php, Php, P1p, phm, Phm, P1m;
        nt.eval(zp, php, Php, P1p);
        nt.eval(zm, phm, Phm, P1m);
        const double w = q.wcos2[i];
        const double K = Php - Phm, Kd = (php - phm) * inv, Ks = -(zp * php - zm * phm) * inv;
        sK += w * K;
        sKd += w * Kd;
        sKdSin += w * Kd * q.sine[i];
        sKs += w * Ks;
    }
    b.limb = r * sK;
    const double dC = -r * sKd, dR = sK - r * sKdSin;
    b.dLimb[0] = 0.5 * (dC - dR);
    b.dLimb[1] = 0.5 * (dC + dR);
    b.dLimb[2] = r * sKs;
    return b;
}

}  // namespace

double barModelValue(double x, double e0, double e1, double sigmaPx, double b0, double b1, double a,
                     double k) {
    const BarBasis b = barBasisAt(x, e0, e1, sigmaPx);
    return b0 + b1 * x + a * b.box + k * b.limb;
}

namespace {

using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;
constexpr int kA = 3, kK = 4;        // the step a and the limb term k among the linear parameters
constexpr double kMinWidthPx = 0.5;  // the edges may not cross (the model needs r > 0)

// The thin-bar fit by variable projection: the linear parameters (the background b0 + b1 u + b2 u^2
// with u = x - xRef: the floor's glow is a smooth bump around the bar, brighter on both sides of a
// thin one than a line allows; the step a; the limb term k) are eliminated exactly for every
// (e0, e1, sigma), and Levenberg-Marquardt runs on those three only. A thin blurred bar has a
// long valley where width, blur, step and limb trade off; with all seven parameters in the damped
// steps the fit crawled along it (0.4 px off after 30 iterations, noise-free). A clipped sample is
// a one-sided residual: it joins the linear solve (at its floor) only where the model would fall
// below that floor.
class BarProblem {
  public:
    struct Eval {
        double cost = 1e300;
        Vec5 lin = Vec5::Zero();
        Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
        Eigen::Vector3d g = Eigen::Vector3d::Zero();
        bool ok = false;
    };

    BarProblem(std::span<const float> samples, std::span<const float> floors, double x0, double xRef,
               const EdgeFitOptions& options, int& clipped)
        : xRef_(xRef), clip_(options.clipLevel) {
        xs_.reserve(samples.size());
        ys_.reserve(samples.size());
        for (size_t i = 0; i < samples.size(); ++i) {
            const double v = samples[i];
            if (!std::isfinite(v)) continue;
            const bool isClipped = v >= clip_;
            clipped += isClipped;
            xs_.push_back(x0 + options.samplePitchPx * static_cast<double>(i));
            ys_.push_back(isClipped ? censoredFloor(floors, i, clip_) : v);
            censored_.push_back(isClipped);
        }
        basis_.resize(xs_.size());
        active_.resize(xs_.size());
    }
    [[nodiscard]] int size() const { return static_cast<int>(xs_.size()); }
    void setFitSigma(bool fit) { fitSigma_ = fit; }

    // The linear optimum, its cost and (withJacobian) the projected normal equations at (e0, e1, sigma).
    [[nodiscard]] Eval evaluate(double e0, double e1, double sigma, bool withJacobian) {
        Eval ev;
        for (size_t i = 0; i < xs_.size(); ++i) basis_[i] = barBasisAt(xs_[i], e0, e1, sigma);
        Mat5 M;
        bool held[5] = {false, false, false, false, false};
        solveLinear(ev, M, held);
        if (!ev.lin.allFinite()) return ev;
        ev.cost = 0;
        for (size_t i = 0; i < xs_.size(); ++i) {
            const double d = ys_[i] - row(i).dot(ev.lin);
            if (!censored_[i] || d > 0) ev.cost += d * d;
        }
        ev.ok = true;
        if (withJacobian) projectedNormalEquations(ev, M, held);
        return ev;
    }

    // lm::minimise's problem: the current point, its evaluation, and one proposed step.
    struct Point {
        double e0 = 0, e1 = 0, sigma = 0;
    };
    Point at;  // the current point
    Eval cur;
    void normalEquations(lm::Matrix<3>& H, lm::Vector<3>& g) const { H = cur.H, g = cur.g; }
    bool propose(const lm::Vector<3>& d, double& cost) {
        q0_ = at.e0 + std::clamp(d[0], -1.0, 1.0), q1_ = at.e1 + std::clamp(d[1], -1.0, 1.0);
        qs_ = fitSigma_ ? std::clamp(at.sigma + std::clamp(d[2], -0.5, 0.5), 0.3, 4.0) : at.sigma;
        if (!(q1_ - q0_ > kMinWidthPx) || !d.allFinite()) return false;
        const Eval next = evaluate(q0_, q1_, qs_, false);
        cost = next.cost;
        return next.ok;
    }
    void accept() {
        at = {q0_, q1_, qs_};
        cur = evaluate(at.e0, at.e1, at.sigma, true);
    }
    [[nodiscard]] bool converged(const lm::Vector<3>& d, double gain, double) const {
        return std::abs(d[0]) + std::abs(d[1]) < 1e-6 && gain < 1e-12 * (1.0 + cur.cost);
    }

    // The first and last unclipped positions.
    void unclippedRange(double& lo, double& hi) const {
        lo = 1e300, hi = -1e300;
        for (size_t i = 0; i < xs_.size(); ++i)
            if (!censored_[i]) lo = std::min(lo, xs_[i]), hi = std::max(hi, xs_[i]);
    }

  private:
    [[nodiscard]] Vec5 row(size_t i) const {
        const BarBasis& b = basis_[i];
        const double u = xs_[i] - xRef_;
        Vec5 g;
        g << 1.0, u, u * u, b.box, b.limb;
        return g;
    }

    // The linear parameters over the active samples, with a and k bounded below by 0; censored
    // samples join while the model falls below the clip there. M: the normal matrix of the chosen
    // solution, held[c]: parameter c held at its bound.
    void solveLinear(Eval& ev, Mat5& M, bool held[5]) {
        for (size_t i = 0; i < xs_.size(); ++i) active_[i] = !censored_[i];
        for (int round = 0; round < 4; ++round) {
            Mat5 M0 = Mat5::Zero();
            Vec5 r0 = Vec5::Zero();
            for (size_t i = 0; i < xs_.size(); ++i)
                if (active_[i]) {
                    const Vec5 gi = row(i);
                    M0 += gi * gi.transpose();
                    r0 += gi * ys_[i];
                }
            boundedSolve(M0, r0, ev, M, held);
            bool changed = false;
            for (size_t i = 0; i < xs_.size(); ++i)
                if (censored_[i] && !active_[i] && row(i).dot(ev.lin) < ys_[i])
                    active_[i] = 1, changed = true;
            if (!changed) break;
        }
    }

    // The bar is brighter than what lies next to it and brightest at its centre line: the step a
    // and the limb term k are not negative. Without these bounds a thin profile has a second
    // minimum, a wider bar with a negative step under a large limb term (0.8 px too wide per
    // edge, noise-free). The best feasible of a, k free or held at 0.
    void boundedSolve(const Mat5& M0, const Vec5& r0, Eval& ev, Mat5& M, bool held[5]) const {
        double best = 1e300;
        for (int mask = 0; mask < 4; ++mask) {
            Mat5 Mm = M0;
            Vec5 rm = r0;
            for (int c = kA; c <= kK; ++c)
                if (mask & (1 << (c - kA)))
                    Mm.row(c).setZero(), Mm.col(c).setZero(), Mm(c, c) = 1.0, rm[c] = 0.0;
            const Vec5 l = Mm.ldlt().solve(rm);
            if (l[kA] < 0.0 || l[kK] < 0.0) continue;
            double sse = 0;
            for (size_t i = 0; i < xs_.size(); ++i)
                if (active_[i]) {
                    const double d = ys_[i] - row(i).dot(l);
                    sse += d * d;
                }
            if (sse < best) {
                best = sse, ev.lin = l, M = Mm;
                for (int c = kA; c <= kK; ++c) held[c] = mask & (1 << (c - kA));
            }
            if (mask == 0) break;  // the unconstrained optimum is feasible
        }
    }

    // Kaufman's Jacobian of the projected residual: the nonlinear derivatives with their component
    // in the linear basis' span removed; the gradient needs no projection (the residual is
    // orthogonal to the basis at the linear optimum).
    void projectedNormalEquations(Eval& ev, const Mat5& M, const bool held[5]) const {
        const double a = ev.lin[kA], k = ev.lin[kK];
        Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
        Eigen::Matrix<double, 5, 3> BtJ = Eigen::Matrix<double, 5, 3>::Zero();
        for (size_t i = 0; i < xs_.size(); ++i) {
            if (!active_[i]) continue;
            const BarBasis& b = basis_[i];
            Vec5 bi = row(i);
            for (int c = kA; c <= kK; ++c)
                if (held[c]) bi[c] = 0.0;  // a held parameter is not in the basis' span
            const Eigen::Vector3d j(a * b.dBox[0] + k * b.dLimb[0], a * b.dBox[1] + k * b.dLimb[1],
                                    fitSigma_ ? a * b.dBox[2] + k * b.dLimb[2] : 0.0);
            const double resid = ys_[i] - row(i).dot(ev.lin);
            JtJ += j * j.transpose();
            BtJ += bi * j.transpose();
            ev.g += j * resid;
        }
        ev.H = JtJ - BtJ.transpose() * M.ldlt().solve(BtJ);
        if (!fitSigma_) ev.H(2, 2) = 1.0, ev.g[2] = 0.0;
    }

    double xRef_, clip_;
    bool fitSigma_ = true;
    std::vector<double> xs_, ys_;
    std::vector<char> censored_, active_;
    std::vector<BarBasis> basis_;
    double q0_ = 0, q1_ = 0, qs_ = 0;  // the proposed point
};

}  // namespace

BarFit fitBarProfile(std::span<const float> samples, double x0, double edge0GuessPx, double edge1GuessPx,
                     const EdgeFitOptions& options, std::span<const float> censoredFloors) {
    BarFit out;
    BarProblem problem(samples, censoredFloors, x0, 0.5 * (edge0GuessPx + edge1GuessPx), options,
                       out.samplesClipped);
    out.samplesUsed = problem.size() - out.samplesClipped;
    // As in fitEdge: a clip hiding the plateau hides the blur too; take it from the caller then.
    const bool fitSigma =
        options.fitSigma && !clipHidesBlur(static_cast<std::size_t>(out.samplesClipped), samples.size());
    problem.setFitSigma(fitSigma);
    if (out.samplesUsed < 8 + 4 || !(edge1GuessPx > edge0GuessPx)) return out;
    problem.at = {edge0GuessPx, edge1GuessPx, std::clamp(options.sigmaGuessPx, 0.3, 4.0)};
    problem.cur = problem.evaluate(problem.at.e0, problem.at.e1, problem.at.sigma, true);
    if (!problem.cur.ok) return out;
    lm::Settings settings;
    settings.maxIterations = options.maxIterations;
    settings.triesPerIteration = 10;
    settings.lambdaMin = 1e-9;
    settings.diagonalFloor = 1e-12;
    (void)lm::minimise<3>(problem, problem.cur.cost, settings);
    const BarProblem::Eval& cur = problem.cur;
    const double e0 = problem.at.e0, e1 = problem.at.e1;
    out.edgePx[0] = e0;
    out.edgePx[1] = e1;
    out.sigmaPx = problem.at.sigma;
    out.background = cur.lin[0];
    out.stepLevel = cur.lin[kA];
    out.limbLevel = cur.lin[kK];
    out.rmsResidual = std::sqrt(cur.cost / out.samplesUsed);
    const Eigen::Matrix3d Hi = (cur.H + 1e-12 * Eigen::Matrix3d::Identity()).inverse();
    if (fitSigma) out.sigmaInformation = Hi(2, 2) > 0 && std::isfinite(Hi(2, 2)) ? 1.0 / Hi(2, 2) : 0.0;
    // The edges' variances, as fitEdge's: the residuals' scatter (the linear parameters and the
    // edges, and the blur when fitted, use up degrees of freedom) through the projected curvature.
    const int dof = out.samplesUsed - 5 - (fitSigma ? 3 : 2);
    for (int side = 0; side < 2; ++side)
        out.edgeSigmaPx[side] =
            dof > 0 ? std::sqrt(std::max(0.0, cur.cost / dof * Hi(side, side))) : std::nan("");
    const double hh = Hi(0, 0) * Hi(1, 1);
    out.edgeCorrelation = hh > 0 ? std::clamp(Hi(0, 1) / std::sqrt(hh), -1.0, 1.0) : 0.0;
    double lo = 0, hi = 0;
    problem.unclippedRange(lo, hi);
    out.ok = std::isfinite(e0) && std::isfinite(e1) && e0 > lo && e1 < hi && e1 - e0 > kMinWidthPx &&
             out.stepLevel + out.limbLevel > 0.0;
    return out;
}

}  // namespace hotgauge::measure
