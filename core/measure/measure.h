// One frame pair -> one diameter: bar edges in both cameras, the true diameter from tangent
// planes, and the paper's method (adaptive virtual-board registration, FFT fusion of the band,
// planar sizing) beside it.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "core/calibration.h"
#include "core/fusion/fft_fusion.h"
#include "core/measure/bar_profiles.h"
#include "core/measure/edge_map.h"
#include "core/measure/virtual_boards.h"

namespace hotgauge::measure {

enum class PlanarMode { On, Off };

// The engine's settings; config's `measurement` section holds one (config/config.h), so a knob
// here is a field and one schema row.
struct MeasureOptions {
    BoardInterpolation boardInterpolation = BoardInterpolation::Exact;
    int virtualBoards = 41;        // cached boards from lambdaMin to lambdaMax
    double lambdaMin = -0.2;       // a little below the low board ...
    double lambdaMax = 1.2;        // ... and above the high one
    double testBandHalfPx = 60.0;  // P_re of the paper's Algorithm 1
    double qrStepDivisor = 10.0;   // paper's rule: step (boards) = ceil((100 - |Q_R|) / divisor)
    ProfileOptions profiles;
    double gamma[2] = {1.0, 1.0};        // camera response exponents (1 = linear)
    double measureHalfLengthMm = 400.0;  // profiles used: within this distance of the measuring section
    int segments = 4;                    // sub-sections for the spread
    int minProfilesPerCamera = 8;
    // The section must be bracketed: in each camera, profiles within measureHalfLengthMm on both
    // sides of it reaching at least this fraction of measureHalfLengthMm past it (100 mm of 400:
    // a head just past the section leaves the planes extrapolated; measure.cpp has the figures).
    // A fraction, so that a shorter configured window still leaves valid pairs.
    double minBracketFraction = 0.25;
    // Narrower silhouettes are not sized: thin bars are fitted whole (edge_model.h, fitBarProfile),
    // unbiased to < 0.05 px per edge from 5 px up; below, width and blur trade off and the bias
    // under noise grows (tests/core/test_edge_model.cpp, BarModel).
    double minBarWidthPx = 5.0;
    double maxResidualMm = 0.8;  // tangency residual above which the views disagree
    // A pair whose diameter is less sure than this is not valid: the geometry (a baseline near the
    // bar's direction), too few or scattered profiles (docs/accuracy.md, "Uncertainty").
    double maxDiameterSigmaMm = 0.25;
    double minAbsQr = 20.0;
    double trimFraction = 0.2;  // of the planar profile diameters, each end
    double bandMarginPx = 4.0;  // fused band: beyond what the profiles across it need
    int bandLengthPx = 384;     // fused band: length along the bar
    // The paper's edge step on the fused band: a structured-forest edge map (loaded by
    // io::configureEdgeMap from measurement.srf_model_file) whose peaks along each profile give
    // the planar method's edges. Null: the model-fitted edges (edge_model.h), the default.
    std::shared_ptr<const EdgeMapDetector> edgeMap;
    double edgeMapSearchPx = 3.0;  // a map's peak is looked for this far from the fitted edge
    // The planar branch (registration, fusion, planar width, Q_R): it adds diameterPlanarMm and
    // Q_R to a measurement and nothing to what the PLC reads. Off: observePair's measurement is
    // final and those fields are NaN.
    PlanarMode planar = PlanarMode::On;
};

// Why a pair is not valid, as text in a fixed buffer: refusing a pair, copying its measurement
// and publishing it allocate nothing (issue #5; std::string's heap began at 16 characters). Holds
// kCapacity characters (the engine's longest reason has 106); longer text is cut there.
class ReasonText {
  public:
    static constexpr std::size_t kCapacity = 127;
    ReasonText() = default;
    ReasonText(std::string_view text) {
        assign(text);
    }                                               // NOLINT(google-explicit-constructor): as std::string was
    ReasonText(const char* text) { assign(text); }  // NOLINT(google-explicit-constructor)
    ReasonText& operator=(std::string_view text) { return assign(text); }
    ReasonText& operator=(const char* text) { return assign(text); }
    // prefix + rest, e.g. "left camera: " and the observation's reason.
    ReasonText& assign(std::string_view prefix, std::string_view rest = {});
    void clear() { size_ = 0, text_[0] = '\0'; }
    [[nodiscard]] bool empty() const { return size_ == 0; }
    [[nodiscard]] std::size_t size() const { return size_; }
    [[nodiscard]] const char* c_str() const { return text_; }
    [[nodiscard]] std::string_view view() const { return {text_, size_}; }
    [[nodiscard]] std::string str() const { return std::string(view()); }
    friend bool operator==(const ReasonText& a, const ReasonText& b) { return a.view() == b.view(); }
    friend bool operator==(const ReasonText& a, std::string_view b) { return a.view() == b; }
    friend bool operator==(const ReasonText& a, const char* b) { return a.view() == std::string_view(b); }

  private:
    char text_[kCapacity + 1] = {};
    std::size_t size_ = 0;
};
std::ostream& operator<<(std::ostream& out, const ReasonText& reason);

struct Measurement {
    bool barPresent = false;
    bool valid = false;
    ReasonText invalidReason;  // empty when valid
    double diameterMm = 0.0;   // true diameter (tangent planes of both cameras)
    // The paper's planar method; NaN when its registration failed (Q_R too low, no bracketing
    // board): validity does not depend on it, the true diameter does not use the registration.
    double diameterPlanarMm = 0.0;
    double heightMm = 0.0;  // axis height above the low board's surface (+ plant datum)
    double qr = 0.0;        // registration quality at the chosen board, -100..100
    double lambda = 0.0;    // chosen virtual board (0 low, 1 high)
    double registrationHeightMm = 0.0;
    int profiles = 0;         // profiles used, both cameras
    double spreadMm = 0.0;    // standard deviation of the sub-section diameters
    double residualMm = 0.0;  // tangency residual
    double radiusSensitivity = 0.0;
    // 1-sigma standard uncertainties of diameterMm and heightMm from what the pair shows (each
    // tangent plane's scatter through the cylinder fit) and the calibration (docs/accuracy.md,
    // "Uncertainty"); NaN when the pair gave no cylinder.
    double diameterSigmaMm = std::nan("");
    double heightSigmaMm = std::nan("");
};

// Where the bar was in one camera's image on the previous pair (the adaptive region of interest).
struct BarTrack {
    bool found = false;
    cv::Point2d centrePx;
    cv::Vec2d axisDir{1, 0};
    double widthPx = 0.0;
};

// The previous pair's board choice, where the planar branch's search starts.
struct BoardTrack {
    bool haveLambda = false;
    double lambda = 0.5;
};

// Carried from one pair to the next: the bar's place in each image and the previous pair's board
// choice. A bar is lost (found = false) when a pair does not find it: the next one searches the
// whole measuring window again. observePair uses `bar` and the counters, registerBand `board`
// alone, so the daemon's observe and register threads each own one part.
struct TrackState {
    BarTrack bar[2];
    std::int64_t trackedSearches = 0, fullSearches = 0;  // coarse searches in the tracked ROI / the window
    BoardTrack board;
};

// The steps' working vectors, kept in PairWork for their capacity only: nothing in them outlives
// a step, they are cleared and refilled, so a reused PairWork allocates none of them again.
struct PairScratch {
    BarObservation obs[2];                     // observePair: the bar in each camera
    BarObservation fusedObs;                   // sizePair: the bar in the fused band
    ProfileScratch profiles;                   // observeBar's own
    std::vector<double> values;                // widths, sub-section diameters, planar diameters
    std::vector<double> axial[2];              // profiles' positions along the fitted axis
    std::vector<char> selected[2], subset[2];  // profiles used, per camera
    std::vector<cv::Vec3d> rayEdge[2][2];      // [camera][side]: rays through the edges (unit)
    std::vector<cv::Vec3d> rayTurn[2][2];      // how each turns per pixel across the bar (rayTurnPerPx)
    std::vector<double> rayVariance[2][2];     // and the variances of their angles across the plane
    std::vector<double> planeVariance, keptVariance;  // one tangent plane's, and its kept rays
    std::vector<cv::Vec3d> rayMid[2];                 // and through the bar's centre line
    std::vector<cv::Vec3d> planeRays, keptRays;       // one tangent plane's rays, and the ones it keeps
    std::vector<double> deviation, sortedDeviation;
    std::vector<cv::Point2d> leftUnd[2], rightUnd[2];  // undistorted edge points, per side
    std::vector<cv::Point2d> mapped[2], near;          // Q_R: right edges on the left image; near the band
    std::vector<cv::Point2f> hull[2], overlap;         // Q_R: the bands' polygons and their intersection
    std::vector<cv::Point2d> planarMm[2];              // sizePair: fused edges on the board, per side
    VirtualBoard board;  // registerBand: the refined board between two cached ones
};

// One pair between the steps of the measurement (the daemon runs each step on its own thread and
// hands this over; `measure()` runs them in a row). Preallocate one per pair in flight and reuse
// it: its images keep their buffers from pair to pair.
struct PairWork {
    Measurement m;
    bool finished = false;  // `m` is final already (the pair was refused: no planar steps)
    bool haveBand = false;  // the registration succeeded: bands to fuse and size
    // The band's frame in the left (undistorted) image: pixel (x, y) of the band is
    // origin + x u + y n; leftToBoardMm maps it to the chosen board's millimetres.
    cv::Point2d origin;
    cv::Vec2d u{1, 0}, n{0, 1};
    cv::Matx33d leftToBoardMm;
    LinearView view[2];    // the frames read through the linearisation tables (valid while they are)
    cv::Mat converted[2];  // a colour or float frame's grey or linear copy, which view[] then reads
    cv::Mat band[2];       // CV_32F linear: left, and right registered onto it
    cv::Mat fused;         // CV_32F
    // band and fused are views of these, which grow to the largest band seen and are then reused
    // whatever the band's size (its height follows the bar's width).
    cv::Mat bandStorage[2], fusedStorage;
    cv::Mat map[2], lin;         // storage of the registration step's scratch (grown the same way)
    cv::Mat unitBand, strength;  // scratch of the sizing step with an edge map
    // The fusion step's FFTW plans and buffers for the band's size: built on the first band and
    // again when the size changes (the band's height follows the bar's width), so one per pair
    // in flight. FftFuser is thread-bound: a PairWork is in one step at a time, whichever thread
    // runs it, and the hand-over between steps orders the accesses.
    std::unique_ptr<fusion::FftFuser> fuser;
    PairScratch scratch;
};

struct CylinderFit;

namespace detail {
struct Line2 {  // a line in an image: a point and the unit direction
    cv::Point2d p;
    cv::Vec2d d;
};
struct QrEval {  // the paper's registration quality at one board (Algorithm 1)
    bool ok = false;
    double qr = 0.0;
    double offsetPx = 0.0;  // (centroid of P_r - centroid of P_l) . n
};
}  // namespace detail

// How the unit ray `ray` through image point `px` turns for one pixel's step `across` (unit, in
// the image) across the bar: the change of its direction; its norm is radians per pixel there.
// An edge's position sigma along its profile times that is its ray's angle sigma.
[[nodiscard]] cv::Vec3d rayTurnPerPx(const CameraModel& camera, const cv::Point2d& px, const cv::Vec3d& ray,
                                     const cv::Point2d& across);

// The measuring point in the world frame: the low board's centre, where the engine sizes the bar.
[[nodiscard]] cv::Vec3d measuringPoint(const calib::StationCalibration& calibration);
// The measuring section's neighbourhood in a camera's image, where the engine profiles the bar.
[[nodiscard]] ProfileWindow measuringWindow(const CameraModel& camera, const cv::Vec3d& measuringPointWorld,
                                            const MeasureOptions& options);

class MeasurementEngine {
  public:
    MeasurementEngine(const calib::StationCalibration& calibration, const MeasureOptions& options);

    // Reentrant: all per-pair state is in `track`, `work` and locals. measure() is the steps in a
    // row; the daemon runs them on its stage threads, so both give the same diameters.
    [[nodiscard]] Measurement measure(const cv::Mat& leftFrame, const cv::Mat& rightFrame,
                                      TrackState& track) const;
    // Step 1, what the PLC reads: the bar's edges in both images, the true diameter and the
    // height from the tangent planes of both cameras, and the pair's validity. work.m is final
    // after it but for the planar method's fields (diameterPlanarMm, qr, lambda,
    // registrationHeightMm), which the planar steps add (NaN, and work.finished, with
    // MeasureOptions::planar off).
    void observePair(const cv::Mat& leftFrame, const cv::Mat& rightFrame, TrackState& track,
                     PairWork& work) const;
    // Planar step 1, the frames' last user (the same frames as observePair's): the paper's adaptive
    // registration (Q_R over the virtual boards) and both bands resampled into `work` (left, and
    // right registered onto it). Nothing to do for a refused pair.
    void registerBand(const cv::Mat& leftFrame, const cv::Mat& rightFrame, BoardTrack& track,
                      PairWork& work) const;
    // Planar step 2: FFT fusion of the bands (nothing to do when the pair is finished or has no band).
    void fusePair(PairWork& work) const;
    // Planar step 3: the planar diameter from the fused band.
    void sizePair(PairWork& work) const;

    // MeasureOptions::planar: whether the planar steps have anything to do.
    [[nodiscard]] bool planarEnabled() const { return opt_.planar == PlanarMode::On; }
    [[nodiscard]] const VirtualBoardSet& boards() const { return boards_; }
    [[nodiscard]] const calib::StationCalibration& calibration() const { return cal_; }
    [[nodiscard]] cv::Vec3d measuringPointWorld() const { return stationCentre_; }

  private:
    // observeBar in the band around the bar of the previous pair, and in the whole measuring
    // window when that finds nothing (the bar lost, or none before); updates track.bar[camera].
    void observeTracked(const LinearView& view, int camera, TrackState& track, BarObservation& obs,
                        ProfileScratch& scratch) const;
    // Both frames as linear views (work.view), through the linearisation tables.
    void linearViews(const cv::Mat& leftFrame, const cv::Mat& rightFrame, PairWork& work) const;
    // The camera whose silhouette is too thin to size (median width < minBarWidthPx), or -1.
    [[nodiscard]] int tooThinCamera(PairScratch& scratch) const;
    // The cylinder tangent to both cameras' planes over the profiles at the section: the true
    // diameter, height, residual, sensitivity and spread into work.m; false when refused.
    bool fitTrueDiameter(PairWork& work) const;
    [[nodiscard]] std::string_view selectSectionProfiles(const cv::Vec3d centres[2], const CylinderFit& first,
                                                         PairScratch& scratch, int& used, int& camera) const;
    [[nodiscard]] double subSectionSpread(const cv::Vec3d centres[2], PairScratch& scratch) const;
    bool searchBoard(const cv::Vec2d& u, const cv::Vec2d& n, const BoardTrack& track, PairScratch& scratch,
                     detail::QrEval& best) const;
    void resampleBand(const detail::Line2 leftLines[2], const cv::Vec2d& u, const cv::Vec2d& n,
                      const VirtualBoard& best, PairWork& work) const;

    calib::StationCalibration cal_;
    MeasureOptions opt_;
    CameraModel cams_[2];
    calib::StationPoseCovariance poseCovariance_;  // how well the calibration fixes the cameras' poses
    VirtualBoardSet boards_;
    cv::Vec3d stationCentre_;
    std::vector<float> lut8_[2], lut16_[2];  // raw value -> linear, per camera (its gamma)
    ProfileWindow window_[2];                // the measuring section's neighbourhood in each image
};

}  // namespace hotgauge::measure
