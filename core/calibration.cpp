// Intrinsics (cv::calibrateCamera), board poses and the joint station fit in the world frame.
#include "core/calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <utility>

#include "core/levenberg_marquardt.h"

namespace hotgauge::calib {
namespace {

std::string fmt(const char* f, double a) {
    char buf[256];
    std::snprintf(buf, sizeof buf, f, a);
    return buf;
}

cv::Vec3d rvecOf(const cv::Matx33d& R) {
    cv::Vec3d r;
    cv::Rodrigues(R, r);
    return r;
}

cv::Matx33d rotationOf(const cv::Vec3d& r) {
    cv::Matx33d R;
    cv::Rodrigues(r, R);
    return R;
}

// Nearest rotation to M (polar decomposition), used to average two rotations.
cv::Matx33d nearestRotation(const cv::Matx33d& M) {
    cv::Mat w, u, vt;
    cv::SVD::compute(cv::Mat(M), w, u, vt);
    cv::Mat R = u * vt;
    if (cv::determinant(R) < 0) {
        u.col(2) *= -1.0;
        R = u * vt;
    }
    return cv::Matx33d(R);
}

// Reprojection RMS (px) of board corners under a board -> camera pose with the full lens model.
double viewRmsPx(const CameraModel& cam, const Pose& boardToWorld, const std::vector<cv::Point3f>& obj,
                 const std::vector<cv::Point2f>& px) {
    double s = 0;
    for (size_t i = 0; i < obj.size(); ++i) {
        const cv::Vec3d X = boardToWorld.toCamera(cv::Vec3d(obj[i].x, obj[i].y, obj[i].z));
        const cv::Point2d p = cam.project(X);
        const double dx = p.x - px[i].x, dy = p.y - px[i].y;
        s += dx * dx + dy * dy;
    }
    return std::sqrt(s / static_cast<double>(obj.size()));
}

// Joint fit of the station: both camera poses (world -> camera) and the high board's pose
// (board -> world); the low board defines the world and is fixed. Residuals are in ideal
// (undistorted) pixels of each camera. Levenberg-Marquardt (core/levenberg_marquardt.h) with a
// numerical Jacobian: 18 unknowns and a few hundred residuals, so simplicity wins over speed.
struct JointProblem {
    static constexpr int kParams = 18;
    using Params = lm::Vector<kParams>;
    std::array<cv::Matx33d, 2> K;
    std::array<std::vector<cv::Point2d>, 2> lowPx, highPx;  // undistorted
    std::vector<cv::Vec3d> obj;
    Pose lowToWorld;

    static Pose poseOf(const Params& p, int at) {
        const cv::Vec3d r(p[at], p[at + 1], p[at + 2]);
        return Pose{rotationOf(r), cv::Vec3d(p[at + 3], p[at + 4], p[at + 5])};
    }

    void residuals(const Params& at, Eigen::VectorXd& res) const {
        res.resize(static_cast<Eigen::Index>(4 * obj.size() * 2));
        const Pose high = poseOf(at, 12);
        Eigen::Index k = 0;
        for (int s = 0; s < 2; ++s) {
            const Pose cam = poseOf(at, 6 * s);
            for (int b = 0; b < 2; ++b) {
                const Pose boardToCam = cam.compose(b == 0 ? lowToWorld : high);
                const std::vector<cv::Point2d>& meas = b == 0 ? lowPx[s] : highPx[s];
                for (size_t i = 0; i < obj.size(); ++i) {
                    const cv::Vec3d X = boardToCam.toCamera(obj[i]);
                    const double u = K[s](0, 0) * X[0] / X[2] + K[s](0, 2);
                    const double v = K[s](1, 1) * X[1] / X[2] + K[s](1, 2);
                    res[k++] = u - meas[i].x;
                    res[k++] = v - meas[i].y;
                }
            }
        }
    }

    static Params pack(const Pose& left, const Pose& right, const Pose& high) {
        Params p;
        const Pose* poses[3] = {&left, &right, &high};
        for (int i = 0; i < 3; ++i) {
            const cv::Vec3d r = rvecOf(poses[i]->R);
            for (int j = 0; j < 3; ++j) {
                p[6 * i + j] = r[j];
                p[6 * i + 3 + j] = poses[i]->t[j];
            }
        }
        return p;
    }

    // lm::minimise's problem.
    Params p, candidate;
    Eigen::VectorXd r, rCandidate, rp, rm;
    double cost = 0, before = 0;

    void normalEquations(lm::Matrix<kParams>& H, lm::Vector<kParams>& g) {
        Eigen::MatrixXd J(r.size(), kParams);
        for (int j = 0; j < kParams; ++j) {
            const double h = (j % 6) < 3 ? 1e-7 : 1e-4;  // radians, millimetres
            Params q = p;
            q[j] += h;
            residuals(q, rp);
            q[j] -= 2 * h;
            residuals(q, rm);
            J.col(j) = (rp - rm) / (2 * h);
        }
        H = J.transpose() * J;
        g = -(J.transpose() * r);
    }
    bool propose(const Params& d, double& c) {
        candidate = p + d;
        residuals(candidate, rCandidate);
        c = rCandidate.squaredNorm();
        return std::isfinite(c);
    }
    void accept() {
        p = candidate;
        std::swap(r, rCandidate);
        before = cost;
        cost = r.squaredNorm();
    }
    [[nodiscard]] bool converged(const Params&, double gain, double) const {
        return gain / std::max(before, 1e-30) < 1e-12;
    }

    Params solve(const Params& start) {
        p = start;
        residuals(p, r);
        cost = r.squaredNorm();
        lm::Settings settings;
        settings.maxIterations = 50;
        settings.triesPerIteration = 10;
        settings.lambdaDown = 0.1;
        settings.lambdaMin = 1e-9;
        (void)lm::minimise<kParams>(*this, cost, settings);
        return p;
    }
};

}  // namespace

IntrinsicsResult calibrateIntrinsics(const std::vector<NamedCorners>& views, cv::Size imageSize,
                                     const BoardSpec& board, const IntrinsicsOptions& options) {
    IntrinsicsResult res;
    const std::vector<cv::Point3f> obj = boardObjectPoints(board);
    std::vector<const NamedCorners*> active;
    for (const NamedCorners& v : views) {
        if (v.cornersPx.size() != obj.size()) {
            res.rejected.push_back({v.name, "has " + std::to_string(v.cornersPx.size()) +
                                                " corners, the board " + std::to_string(obj.size())});
        } else {
            active.push_back(&v);
        }
    }
    auto tooFew = [&](const std::string& what) {
        res.error = "too few views for the intrinsics: " + std::to_string(active.size()) + " " + what +
                    ", at least " + std::to_string(options.minViews) + " are needed";
        for (const RejectedView& r : res.rejected) res.error += "\n  rejected " + r.name + ": " + r.reason;
    };
    if (static_cast<int>(active.size()) < options.minViews) {
        tooFew("with the board found");
        return res;
    }
    for (int round = 0; round < 2; ++round) {
        std::vector<std::vector<cv::Point3f>> objs(active.size(), obj);
        std::vector<std::vector<cv::Point2f>> imgs;
        for (const NamedCorners* v : active) imgs.push_back(v->cornersPx);
        cv::Mat K, dist, stdIn, stdEx, perView;
        std::vector<cv::Mat> rvecs, tvecs;
        res.k3Fixed = static_cast<int>(active.size()) < options.fitK3MinViews;
        const int flags = res.k3Fixed ? cv::CALIB_FIX_K3 : 0;
        double rms = 0;
        try {
            rms = cv::calibrateCamera(
                objs, imgs, imageSize, K, dist, rvecs, tvecs, stdIn, stdEx, perView, flags,
                cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-12));
        } catch (const cv::Exception& e) {
            res.error = std::string("cv::calibrateCamera failed: ") + e.what();
            return res;
        }
        res.intrinsics = Intrinsics::fromOpenCv(K, dist, imageSize);
        res.rmsPx = rms;
        std::vector<double> errs(active.size());
        for (size_t i = 0; i < active.size(); ++i) errs[i] = perView.at<double>(static_cast<int>(i));
        if (round == 1) {
            res.used.clear();
            for (const NamedCorners* v : active) res.used.push_back(v->name);
            res.usedRmsPx = errs;
            break;
        }
        std::vector<double> sorted = errs;
        std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
        const double limit =
            std::max(options.outlierFactor * sorted[sorted.size() / 2], options.outlierFloorPx);
        std::vector<const NamedCorners*> kept;
        for (size_t i = 0; i < active.size(); ++i) {
            if (errs[i] > limit) {
                res.rejected.push_back({active[i]->name, fmt("reprojection RMS %.3f px", errs[i]) +
                                                             fmt(" above the outlier limit %.3f px", limit)});
            } else {
                kept.push_back(active[i]);
            }
        }
        if (kept.size() == active.size()) {
            for (const NamedCorners* v : active) res.used.push_back(v->name);
            res.usedRmsPx = errs;
            break;
        }
        active = kept;
        if (static_cast<int>(active.size()) < options.minViews) {
            tooFew("left after dropping outliers");
            return res;
        }
    }
    const Intrinsics& in = res.intrinsics;
    if (!(in.fxPx > 0) || !(in.fyPx > 0) || !std::isfinite(in.cxPx) || !std::isfinite(in.cyPx) ||
        !std::isfinite(in.k1 + in.k2 + in.p1 + in.p2 + in.k3)) {
        res.error =
            "cv::calibrateCamera returned an invalid camera (focal or distortion not finite/positive)";
        return res;
    }
    res.ok = true;
    return res;
}

std::vector<cv::Point2d> undistortPixels(const std::vector<cv::Point2f>& cornersPx,
                                         const Intrinsics& intrinsics) {
    CameraModel cam{intrinsics, Pose{}};
    std::vector<cv::Point2d> out;
    out.reserve(cornersPx.size());
    for (const cv::Point2f& p : cornersPx) {
        const cv::Point2d n = cam.pixelToNormalised(cv::Point2d(p.x, p.y));
        out.emplace_back(intrinsics.fxPx * n.x + intrinsics.cxPx, intrinsics.fyPx * n.y + intrinsics.cyPx);
    }
    return out;
}

BoardPose estimateBoardPose(const std::vector<cv::Point2f>& cornersPx, const Intrinsics& intrinsics,
                            const BoardSpec& board) {
    const std::vector<cv::Point3f> obj = boardObjectPoints(board);
    const cv::Mat K(intrinsics.cameraMatrix());
    const cv::Mat dist = intrinsics.distortionCoeffs();
    cv::Mat rvec, tvec;
    cv::solvePnP(obj, cornersPx, K, dist, rvec, tvec, false, cv::SOLVEPNP_IPPE);
    cv::solvePnPRefineLM(obj, cornersPx, K, dist, rvec, tvec,
                         cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 100, 1e-12));
    BoardPose bp;
    bp.boardToCamera = Pose{rotationOf(cv::Vec3d(rvec)), cv::Vec3d(tvec)};
    bp.rmsPx = viewRmsPx(CameraModel{intrinsics, Pose{}}, bp.boardToCamera, obj, cornersPx);
    return bp;
}

namespace {

// The fit against what the plant says: the low->high separation and the cameras' heights. Every
// distance the fit finds scales with the square size, so the message names the square size the
// given heights imply (8 typed for 80 is the mistake this catches).
std::vector<std::string> heightMismatches(const StationInput& in, const StationCalibration& cal) {
    std::vector<std::string> off;
    const double square = in.board.squareMm;
    if (in.givenLowHeightMm && in.givenHighHeightMm) {
        const double given = *in.givenHighHeightMm - *in.givenLowHeightMm;
        const double diff = cal.highBoardHeightMm - given;
        if (std::abs(diff) > in.separationToleranceMm) {
            off.push_back(
                fmt("the measured low->high board separation %.1f mm", cal.highBoardHeightMm) +
                fmt(" differs from the given one (%.1f mm", given) +
                fmt(" from the plant heights) by %+.1f mm", diff) +
                fmt(", more than %.1f mm: check the heights, the board placement and the square size",
                    in.separationToleranceMm) +
                fmt(" (%.2f mm given; the heights imply", square) +
                fmt(" %.2f mm)", square * given / cal.highBoardHeightMm));
        }
    }
    if (in.givenCameraHeightMm) {
        for (int s = 0; s < 2; ++s) {
            const double measured = cal.cameras[static_cast<size_t>(s)].centreWorldMm()[2];
            const double given = *in.givenCameraHeightMm - cal.plantDatumMm();  // above the low board
            const double diff = measured - given;
            if (std::abs(diff) <= in.cameraHeightToleranceMm) continue;
            off.push_back(std::string("the ") + sideName(static_cast<Side>(s)) +
                          fmt(" camera comes out %.1f mm above the low board", measured) +
                          fmt(", the given camera height puts it %.1f mm above", given) +
                          fmt(" (%+.1f mm", diff) +
                          fmt(", more than %.1f mm): check the camera height", in.cameraHeightToleranceMm) +
                          fmt(" and the square size (%.2f mm given; the camera height implies", square) +
                          fmt(" %.2f mm)", measured > 0 ? square * given / measured : 0.0));
        }
    }
    return off;
}

// Each camera's own view of the station before the joint fit: its pose through the low board and
// the high board's pose through it.
struct FirstGuess {
    std::array<Pose, 2> worldToCam;
    std::array<Pose, 2> highViaCam;
};

// Both cameras' board poses from their own corners (solvePnP), the joint problem's measurements,
// and the shots' corners kept in the calibration. False (out.error says why) for a shot with the
// wrong corner count or when OpenCV gives up.
bool firstGuess(const StationInput& in, const std::vector<cv::Point3f>& obj, JointProblem& prob,
                FirstGuess& guess, StationResult& out) {
    try {
        for (int s = 0; s < 2; ++s) {
            const size_t k = static_cast<size_t>(s);
            for (const NamedCorners* nc : {&in.low[s], &in.high[s]}) {
                if (nc->cornersPx.size() != obj.size()) {
                    out.error = nc->name + ": " + std::to_string(nc->cornersPx.size()) +
                                " corners, the board has " + std::to_string(obj.size());
                    return false;
                }
            }
            CameraCalibration& cc = out.calibration.cameras[k];
            cc.intrinsics = in.intrinsics[k];
            const BoardPose low = estimateBoardPose(in.low[s].cornersPx, cc.intrinsics, in.board);
            const BoardPose high = estimateBoardPose(in.high[s].cornersPx, cc.intrinsics, in.board);
            guess.worldToCam[k] = low.boardToCamera.compose(prob.lowToWorld.inverse());
            guess.highViaCam[k] = guess.worldToCam[k].inverse().compose(high.boardToCamera);
            prob.K[k] = cc.intrinsics.cameraMatrix();
            prob.lowPx[k] = undistortPixels(in.low[s].cornersPx, cc.intrinsics);
            prob.highPx[k] = undistortPixels(in.high[s].cornersPx, cc.intrinsics);
            cc.low.image = in.low[s].name;
            cc.high.image = in.high[s].name;
            for (const cv::Point2f& p : in.low[s].cornersPx) cc.low.cornersPx.emplace_back(p.x, p.y);
            for (const cv::Point2f& p : in.high[s].cornersPx) cc.high.cornersPx.emplace_back(p.x, p.y);
            cc.low.cornersUndistortedPx = prob.lowPx[k];
            cc.high.cornersUndistortedPx = prob.highPx[k];
        }
    } catch (const cv::Exception& e) {
        out.error = std::string("board pose estimation failed (OpenCV: ") + e.what() + ")";
        return false;
    }
    return true;
}

// Agreement of the two cameras on the high board, each through its own low-board pose.
void highBoardAgreement(const std::vector<cv::Vec3d>& objd, const FirstGuess& guess,
                        StationCalibration& cal) {
    double maxMm = 0, zSum[2] = {0, 0};
    for (const cv::Vec3d& X : objd) {
        const cv::Vec3d a = guess.highViaCam[0].toCamera(X), b = guess.highViaCam[1].toCamera(X);
        maxMm = std::max(maxMm, cv::norm(a - b));
        zSum[0] += a[2];
        zSum[1] += b[2];
    }
    cal.highLeftRightMaxMm = maxMm;
    cal.highLeftRightHeightMm = (zSum[1] - zSum[0]) / static_cast<double>(objd.size());
}

// Both camera poses and the high board's refined together over all four shots, from the first
// guess (the high board midway between the cameras' views of it). False when the fit diverges
// or puts a camera below the low board.
bool jointFit(const StationInput& in, const std::vector<cv::Point3f>& obj, JointProblem& prob,
              const FirstGuess& guess, StationResult& out) {
    StationCalibration& cal = out.calibration;
    Pose highInit{nearestRotation(guess.highViaCam[0].R + guess.highViaCam[1].R),
                  0.5 * (guess.highViaCam[0].t + guess.highViaCam[1].t)};
    const JointProblem::Params p =
        prob.solve(JointProblem::pack(guess.worldToCam[0], guess.worldToCam[1], highInit));
    Eigen::VectorXd r;
    prob.residuals(p, r);
    if (!r.allFinite()) {
        out.error = "the joint fit of the station diverged (a board behind a camera?)";
        return false;
    }
    cal.stationRmsPx = std::sqrt(r.squaredNorm() / static_cast<double>(r.size() / 2));
    cal.highBoardToWorld = JointProblem::poseOf(p, 12);
    for (int s = 0; s < 2; ++s) {
        CameraCalibration& cc = cal.cameras[static_cast<size_t>(s)];
        cc.worldToCamera = JointProblem::poseOf(p, 6 * s);
        cc.low.boardToCamera = cc.worldToCamera.compose(prob.lowToWorld);
        cc.high.boardToCamera = cc.worldToCamera.compose(cal.highBoardToWorld);
        const CameraModel camOnly{cc.intrinsics, Pose{}};
        cc.low.rmsPx = viewRmsPx(camOnly, cc.low.boardToCamera, obj, in.low[s].cornersPx);
        cc.high.rmsPx = viewRmsPx(camOnly, cc.high.boardToCamera, obj, in.high[s].cornersPx);
        if (!(cc.centreWorldMm()[2] > 0)) {
            out.error = std::string("the ") + sideName(static_cast<Side>(s)) +
                        " camera comes out below the low board: the corner order is inconsistent";
            return false;
        }
    }
    return true;
}

// The fitted high board's height above the low one and its tilt; false when it is not above.
bool highBoardFigures(const std::vector<cv::Vec3d>& objd, StationResult& out) {
    StationCalibration& cal = out.calibration;
    double zc = 0;
    for (const cv::Vec3d& X : objd) zc += cal.highBoardToWorld.toCamera(X)[2];
    cal.highBoardHeightMm = zc / static_cast<double>(objd.size());
    const cv::Vec3d upHigh =
        -cv::Vec3d(cal.highBoardToWorld.R(0, 2), cal.highBoardToWorld.R(1, 2), cal.highBoardToWorld.R(2, 2));
    cal.highBoardTiltDeg = std::acos(std::clamp(upHigh[2], -1.0, 1.0)) * 180.0 / CV_PI;
    if (!(cal.highBoardHeightMm > 0)) {
        out.error = fmt("the high board comes out %.1f mm above the low one: it must be higher",
                        cal.highBoardHeightMm);
        return false;
    }
    return true;
}

// The fit against the given heights (an error unless accepted, then warnings) and the warnings
// of a tilted high board or cameras that disagree on it.
bool checkAgainstPlant(const StationInput& in, StationResult& out) {
    StationCalibration& cal = out.calibration;
    if (const std::vector<std::string> off = heightMismatches(in, cal); !off.empty()) {
        if (!in.acceptHeightMismatch) {
            out.heightMismatch = true;
            out.error = off[0];
            for (size_t i = 1; i < off.size(); ++i) out.error += "; " + off[i];
            return false;
        }
        cal.warnings.insert(cal.warnings.end(), off.begin(), off.end());
    }
    if (cal.highBoardTiltDeg > 1.0) {
        cal.warnings.push_back(
            fmt("the high board is tilted %.2f deg against the low one", cal.highBoardTiltDeg));
    }
    if (cal.highLeftRightMaxMm > 5.0) {
        cal.warnings.push_back(
            fmt("the two cameras disagree on the high board by up to %.1f mm", cal.highLeftRightMaxMm));
    }
    return true;
}

}  // namespace

Pose perturbedPose(const Pose& worldToCamera, const cv::Vec3d& rotation, const cv::Vec3d& shift) {
    cv::Matx33d turn;
    cv::Rodrigues(rotation, turn);
    // World rays turn by `turn`: X_cam = R turn^T (X - C').
    const cv::Matx33d R = worldToCamera.R * turn.t();
    const cv::Vec3d centre = worldToCamera.centreWorld() + shift;
    return Pose{R, -(R * centre)};
}

StationPoseCovariance stationPoseCovariance(const StationCalibration& cal) {
    using P = JointProblem::Params;
    StationPoseCovariance out = StationPoseCovariance::zeros();
    JointProblem prob;
    for (const cv::Point3f& o : boardObjectPoints(cal.board)) prob.obj.emplace_back(o.x, o.y, o.z);
    for (int s = 0; s < 2; ++s) {
        const CameraCalibration& c = cal.cameras[static_cast<size_t>(s)];
        prob.K[static_cast<size_t>(s)] = c.intrinsics.cameraMatrix();
        prob.lowPx[static_cast<size_t>(s)] = c.low.cornersUndistortedPx;
        prob.highPx[static_cast<size_t>(s)] = c.high.cornersUndistortedPx;
        if (c.low.cornersUndistortedPx.size() != prob.obj.size() ||
            c.high.cornersUndistortedPx.size() != prob.obj.size())
            return out;
    }
    prob.lowToWorld = lowBoardToWorld();
    const Pose cams[2] = {cal.cameras[0].worldToCamera, cal.cameras[1].worldToCamera};
    prob.p = JointProblem::pack(cams[0], cams[1], cal.highBoardToWorld);
    prob.residuals(prob.p, prob.r);
    lm::Matrix<JointProblem::kParams> H;
    lm::Vector<JointProblem::kParams> g;
    prob.normalEquations(H, g);
    const double dof = static_cast<double>(prob.r.size()) - JointProblem::kParams;
    if (dof <= 0) return out;
    const lm::Matrix<JointProblem::kParams> covP = prob.r.squaredNorm() / dof * H.inverse();
    // From the fit's parameters (each camera's world -> camera rotation vector and translation)
    // to a turn about the centre and a shift of it: p = p0 + G theta near the solution.
    Eigen::Matrix<double, JointProblem::kParams, 12> G =
        Eigen::Matrix<double, JointProblem::kParams, 12>::Zero();
    constexpr double kStep[2] = {1e-7, 1e-4};
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 6; ++j) {
            P q[2];
            for (int sgn = 0; sgn < 2; ++sgn) {
                cv::Vec3d rot(0, 0, 0), shift(0, 0, 0);
                (j < 3 ? rot : shift)[j % 3] = (sgn ? 1.0 : -1.0) * kStep[j / 3];
                Pose moved[2] = {cams[0], cams[1]};
                moved[k] = perturbedPose(cams[k], rot, shift);
                q[sgn] = JointProblem::pack(moved[0], moved[1], cal.highBoardToWorld);
            }
            G.col(6 * k + j) = (q[1] - q[0]) / (2 * kStep[j / 3]);
        }
    // theta = G+ (p - p0) over the cameras' twelve parameters (G's camera rows are invertible).
    const Eigen::Matrix<double, 12, 12> Gc = G.topRows<12>();
    const Eigen::Matrix<double, 12, 12> Gi = Gc.inverse();
    const Eigen::Matrix<double, 12, 12> cov = Gi * covP.topLeftCorner<12, 12>() * Gi.transpose();
    if (!cov.allFinite()) return out;
    for (int r = 0; r < 12; ++r)
        for (int c = 0; c < 12; ++c) out(r, c) = cov(r, c);
    return out;
}

Pose lowBoardToWorld() { return Pose{cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, -1), cv::Vec3d(0, 0, 0)}; }

StationResult calibrateStation(const StationInput& in) {
    StationResult out;
    StationCalibration& cal = out.calibration;
    cal.board = in.board;
    cal.givenLowHeightMm = in.givenLowHeightMm;
    cal.givenHighHeightMm = in.givenHighHeightMm;
    const std::vector<cv::Point3f> obj = boardObjectPoints(in.board);
    std::vector<cv::Vec3d> objd;
    for (const cv::Point3f& p : obj) objd.emplace_back(p.x, p.y, p.z);

    JointProblem prob;
    prob.obj = objd;
    prob.lowToWorld = lowBoardToWorld();
    FirstGuess guess;
    if (!firstGuess(in, obj, prob, guess, out)) return out;
    highBoardAgreement(objd, guess, cal);
    if (!jointFit(in, obj, prob, guess, out) || !highBoardFigures(objd, out) || !checkAgainstPlant(in, out))
        return out;
    out.ok = true;
    return out;
}

}  // namespace hotgauge::calib
