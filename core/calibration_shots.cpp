// calibrateShots: detection over every shot, intrinsics, board shots, station fit.
#include "core/calibration_shots.h"

namespace hotgauge::calib {

namespace {

std::string sizeText(cv::Size s) { return std::to_string(s.width) + " x " + std::to_string(s.height); }

// The size all shots of one camera must share: fixed by the expectation or the first image.
struct SizeGuard {
    std::optional<cv::Size> size;
    std::string from;

    std::string check(const cv::Mat& img, const std::string& name) {
        if (!size) {
            size = img.size();
            from = name;
            return {};
        }
        if (img.size() == *size) return {};
        return name + ": image is " + sizeText(img.size()) + " px, but " + from + " is " + sizeText(*size) +
               " px (all shots of one camera must have one size)";
    }
};

// The first shots without the board are looked at for the board one inner corner smaller each
// way (the squares counted instead of the inner corners): found in two of them, the calibration
// stops and says so, rather than search every shot for a board of a size that is not there. Two,
// because OpenCV can find a smaller grid inside a board that is only partly in view (an
// intrinsics view without the board is only rejected); a board shot without it ends the
// calibration anyway, so one there is enough to say why.
class BoardSizeGuard {
  public:
    // `fatal`: a board shot, whose board not found ends the calibration anyway; one hit says why.
    std::string check(const cv::Mat& img, const BoardDetection& d, const BoardSpec& board,
                      const std::string& where, bool fatal) {
        if (d.found) found_ = true;
        if (d.found || found_ || looked_ >= kShotsLookedAt) return {};
        ++looked_;
        const std::optional<BoardSpec> meant = suggestBoardSize(img, board);
        if (!meant || (++hits_ < kHitsToStop && !fatal)) return {};
        const std::string given =
            std::to_string(board.innerCornersX) + "x" + std::to_string(board.innerCornersY);
        const std::string m =
            std::to_string(meant->innerCornersX) + "x" + std::to_string(meant->innerCornersY);
        return where + ": no checkerboard of " + given + " inner corners, but one of " + m +
               " is there: did you mean " + m +
               " (inner corners)? The board size (--board, station.board) counts the inner corners, where "
               "the "
               "black and white squares meet: a board of " +
               given + " squares has " + m + " inner corners";
    }

  private:
    static constexpr int kShotsLookedAt = 3, kHitsToStop = 2;
    int looked_ = 0, hits_ = 0;
    bool found_ = false;
};

const std::string& whereOf(const ShotImage& s) { return s.where.empty() ? s.name : s.where; }

ShotCalibration failure(ShotError kind, std::string message) {
    ShotCalibration r;
    r.errorKind = kind;
    r.error = std::move(message);
    return r;
}

}  // namespace

ShotCalibration calibrateShots(const ShotSet& shots, const ShotOptions& opt) {
    auto say = [&](const std::string& line) {
        if (opt.progress) opt.progress(line);
    };
    StationInput in;
    in.board = opt.board;
    in.givenLowHeightMm = opt.givenLowHeightMm;
    in.givenHighHeightMm = opt.givenHighHeightMm;
    in.separationToleranceMm = opt.separationToleranceMm;
    in.givenCameraHeightMm = opt.givenCameraHeightMm;
    in.cameraHeightToleranceMm = opt.cameraHeightToleranceMm;
    in.acceptHeightMismatch = opt.acceptHeightMismatch;
    std::array<CameraCalibration, 2> cams;
    BoardSizeGuard boardSize;
    for (Side side : {Side::Left, Side::Right}) {
        const size_t k = static_cast<size_t>(sideIndex(side));
        const char* name = sideName(side);
        SizeGuard size;
        if (shots.expectedSize[k]) {
            size.size = shots.expectedSize[k];
            size.from = std::string("the configured ") + name + " camera";
        }
        if (shots.givenIntrinsics[k]) {
            cams[k].intrinsics = *shots.givenIntrinsics[k];
            cams[k].intrinsicsSource = "config";
            cams[k].k3Fixed = false;
            if (!size.size && cams[k].intrinsics.imageSize.area() > 0) {
                size.size = cams[k].intrinsics.imageSize;
                size.from = std::string("the configured ") + name + " intrinsics";
            }
            say(std::string(name) + " intrinsics from the configuration");
        } else {
            const std::vector<ShotImage>& views = shots.intrinsics[k];
            if (views.empty())
                return failure(ShotError::BadImage, std::string("no intrinsics shots for the ") + name +
                                                        " camera, and no intrinsics for it in a config");
            std::vector<NamedCorners> found;
            std::vector<RejectedView> notFound;
            for (size_t i = 0; i < views.size(); ++i) {
                cv::Mat img;
                if (std::string err = views[i].load(img); !err.empty())
                    return failure(ShotError::BadImage, err);
                if (std::string err = size.check(img, whereOf(views[i])); !err.empty())
                    return failure(ShotError::BadImage, err);
                const BoardDetection d = detectBoard(img, opt.board);
                if (std::string err = boardSize.check(img, d, opt.board, whereOf(views[i]), false);
                    !err.empty())
                    return failure(ShotError::Failed, err);
                say(std::string(name) + " intrinsics " + std::to_string(i + 1) + "/" +
                    std::to_string(views.size()) + " " + views[i].name + ": " +
                    (d.found ? "board found" : d.error));
                if (d.found)
                    found.push_back({views[i].name, d.cornersPx});
                else
                    notFound.push_back({views[i].name, d.error});
            }
            IntrinsicsResult r = calibrateIntrinsics(found, *size.size, opt.board, opt.intrinsics);
            r.rejected.insert(r.rejected.begin(), notFound.begin(), notFound.end());
            if (!r.ok) {
                std::string msg = std::string(name) + " camera: " + r.error;
                for (const RejectedView& v : notFound) msg += "\n  rejected " + v.name + ": " + v.reason;
                return failure(ShotError::Failed, msg);
            }
            cams[k].intrinsics = r.intrinsics;
            cams[k].intrinsicsSource = "shots";
            cams[k].intrinsicsRmsPx = r.rmsPx;
            cams[k].k3Fixed = r.k3Fixed;
            cams[k].viewsUsed = r.used;
            cams[k].viewsRejected = r.rejected;
        }
        for (bool high : {false, true}) {
            const ShotImage& shot = high ? shots.high[k] : shots.low[k];
            cv::Mat img;
            if (std::string err = shot.load(img); !err.empty()) return failure(ShotError::BadImage, err);
            if (std::string err = size.check(img, whereOf(shot)); !err.empty())
                return failure(ShotError::BadImage, err);
            const BoardDetection d = detectBoard(img, opt.board);
            if (std::string err = boardSize.check(img, d, opt.board, whereOf(shot), true); !err.empty())
                return failure(ShotError::Failed, err);
            if (!d.found) return failure(ShotError::Failed, whereOf(shot) + ": " + d.error);
            (high ? in.high[k] : in.low[k]) = {shot.name, d.cornersPx};
            say(std::string(name) + (high ? " high" : " low") + " board " + shot.name + ": board found");
        }
        cams[k].intrinsics.imageSize = *size.size;
        in.intrinsics[k] = cams[k].intrinsics;
    }
    const StationResult st = calibrateStation(in);
    if (!st.ok) return failure(st.heightMismatch ? ShotError::HeightMismatch : ShotError::Failed, st.error);
    ShotCalibration out;
    out.calibration = st.calibration;
    for (size_t k = 0; k < 2; ++k) {
        CameraCalibration& c = out.calibration.cameras[k];
        c.intrinsicsSource = cams[k].intrinsicsSource;
        c.intrinsicsRmsPx = cams[k].intrinsicsRmsPx;
        c.k3Fixed = cams[k].k3Fixed;
        c.viewsUsed = cams[k].viewsUsed;
        c.viewsRejected = cams[k].viewsRejected;
    }
    return out;
}

}  // namespace hotgauge::calib
