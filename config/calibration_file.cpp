// Calibration file: rendering StationCalibration as commented YAML and reading it back, field by field.
#include "config/calibration_file.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace hotgauge::config {
namespace {

// ---- Writing -----------------------------------------------------------------------------

// Shortest text that reads back as the same double.
std::string num(double v) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

std::string quoted(const std::string& s) {
    std::string out = "\"";
    for (char ch : s) {
        if (ch == '"' || ch == '\\') {
            out += '\\';
            out += ch;
        } else if (ch == '\n') {
            out += "\\n";
        } else if (static_cast<unsigned char>(ch) < 0x20) {
            out += ' ';
        } else {
            out += ch;
        }
    }
    return out + "\"";
}

// Appended piece by piece: `"[" + std::string` trips GCC 12's -Wrestrict false positive (PR 105329).
std::string vec3(const cv::Vec3d& v) {
    std::string out = "[";
    out += num(v[0]);
    out += ", ";
    out += num(v[1]);
    out += ", ";
    out += num(v[2]);
    out += "]";
    return out;
}

void writePose(std::ostringstream& o, const std::string& ind, const char* key, const Pose& p,
               const char* comment) {
    o << ind << key << ":  # " << comment << "\n";
    o << ind << "  rotation: [";
    for (int r = 0; r < 3; ++r) {
        o << (r ? ", " : "") << "[" << num(p.R(r, 0)) << ", " << num(p.R(r, 1)) << ", " << num(p.R(r, 2))
          << "]";
    }
    o << "]\n";
    o << ind << "  translation_mm: " << vec3(p.t) << "\n";
}

void writeCorners(std::ostringstream& o, const std::string& ind, const char* key,
                  const std::vector<cv::Point2d>& c, int perRow) {
    o << ind << key << ":\n";
    for (size_t i = 0; i < c.size(); ++i) {
        if (i % static_cast<size_t>(perRow) == 0)
            o << ind << "  - ";
        else
            o << ", ";
        // One line per row of the board; flow style keeps 54 corners readable.
        if (i % static_cast<size_t>(perRow) == 0) o << "[";
        o << "[" << num(c[i].x) << ", " << num(c[i].y) << "]";
        if (i % static_cast<size_t>(perRow) == static_cast<size_t>(perRow) - 1 || i + 1 == c.size())
            o << "]\n";
    }
}

void writeBoardView(std::ostringstream& o, const char* key, const calib::CameraBoardView& v, int nx) {
    const std::string ind = "        ";
    o << "      " << key << ":\n";
    o << ind << "image: " << quoted(v.image) << "\n";
    o << ind << "rms_px: " << num(v.rmsPx) << "  # reprojection RMS of this shot in the station fit\n";
    writePose(o, ind, "board_to_camera", v.boardToCamera,
              "X_camera = R X_board + t (= world_to_camera * board_to_world)");
    o << ind << "# Corners in board order (row y = 0 first, x along each row), one board row per line.\n";
    writeCorners(o, ind, "corners_px", v.cornersPx, nx);
    o << ind << "# The same corners with the lens distortion removed (ideal pinhole, same camera matrix).\n";
    writeCorners(o, ind, "corners_undistorted_px", v.cornersUndistortedPx, nx);
}

// ---- Reading -------------------------------------------------------------------------------

struct Failure {
    std::string message;
};

class Reader {
  public:
    explicit Reader(std::string name) : name_(std::move(name)) {}

    [[noreturn]] void fail(const YAML::Node& at, const std::string& path, const std::string& why) const {
        const YAML::Mark m = at.Mark();
        throw Failure{name_ + ":" + std::to_string(std::max(m.line, 0) + 1) + ":" +
                      std::to_string(std::max(m.column, 0) + 1) + ": " + path + ": " + why};
    }

    // A mapping with exactly these keys allowed (no unknown, no duplicate).
    void mapping(const YAML::Node& n, const std::string& path,
                 std::initializer_list<const char*> allowed) const {
        if (!n.IsMap()) fail(n, path, "expected a mapping");
        std::set<std::string> seen;
        for (const auto& kv : n) {
            const std::string k = kv.first.as<std::string>();
            if (std::find_if(allowed.begin(), allowed.end(), [&](const char* a) { return k == a; }) ==
                allowed.end()) {
                fail(kv.first, join(path, k), "unknown key");
            }
            if (!seen.insert(k).second) fail(kv.first, join(path, k), "duplicate key");
        }
    }

    YAML::Node required(const YAML::Node& map, const std::string& path, const char* key) const {
        const YAML::Node n = map[key];
        if (!n.IsDefined() || n.IsNull()) fail(map, join(path, key), "missing");
        return n;
    }

    double real(const YAML::Node& n, const std::string& path) const {
        if (!n.IsScalar()) fail(n, path, "expected a number");
        const std::string& s = n.Scalar();
        std::string lower;
        for (char ch : s) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
        if (!lower.empty() && (lower[0] == '+' || lower[0] == '-')) lower.erase(0, 1);
        if (lower == ".nan" || lower == ".inf" || lower == "nan" || lower == "inf" || lower == "infinity") {
            fail(n, path, "not finite ('" + s + "')");
        }
        const char* b = s.data();
        const char* e = s.data() + s.size();
        if (b != e && *b == '+') ++b;
        double v = 0;
        const auto r = std::from_chars(b, e, v);
        if (r.ec != std::errc() || r.ptr != e) fail(n, path, "'" + s.substr(0, 40) + "' is not a number");
        if (!std::isfinite(v)) fail(n, path, "not finite");
        return v;
    }

    int integer(const YAML::Node& n, const std::string& path) const {
        const double v = real(n, path);
        if (v != std::floor(v) || std::abs(v) > 1e9) fail(n, path, "expected an integer");
        return static_cast<int>(v);
    }

    bool boolean(const YAML::Node& n, const std::string& path) const {
        if (n.IsScalar()) {
            if (n.Scalar() == "true") return true;
            if (n.Scalar() == "false") return false;
        }
        fail(n, path, "expected true or false");
    }

    std::string string(const YAML::Node& n, const std::string& path) const {
        if (!n.IsScalar()) fail(n, path, "expected a string");
        return n.Scalar();
    }

    std::vector<double> reals(const YAML::Node& n, const std::string& path, size_t count) const {
        if (!n.IsSequence() || n.size() != count) {
            fail(n, path,
                 "expected a sequence of " + std::to_string(count) + " numbers" +
                     (n.IsSequence() ? ", got " + std::to_string(n.size()) : ""));
        }
        std::vector<double> v;
        for (size_t i = 0; i < count; ++i) v.push_back(real(n[i], path + "[" + std::to_string(i) + "]"));
        return v;
    }

    cv::Vec3d vec3(const YAML::Node& n, const std::string& path) const {
        const std::vector<double> v = reals(n, path, 3);
        return {v[0], v[1], v[2]};
    }

    cv::Matx33d matrix3(const YAML::Node& n, const std::string& path) const {
        if (!n.IsSequence() || n.size() != 3)
            fail(n, path, "expected a 3 x 3 matrix (three rows of three numbers)");
        cv::Matx33d m;
        for (int r = 0; r < 3; ++r) {
            const std::vector<double> row = reals(n[r], path + "[" + std::to_string(r) + "]", 3);
            for (int c = 0; c < 3; ++c) m(r, c) = row[static_cast<size_t>(c)];
        }
        return m;
    }

    Pose pose(const YAML::Node& map, const std::string& path, const char* key) const {
        const std::string p = join(path, key);
        const YAML::Node n = required(map, path, key);
        mapping(n, p, {"rotation", "translation_mm"});
        Pose pose;
        pose.R = matrix3(required(n, p, "rotation"), p + ".rotation");
        const cv::Matx33d should = pose.R * pose.R.t() - cv::Matx33d::eye();
        if (cv::norm(should, cv::NORM_INF) > 1e-6 || cv::determinant(pose.R) < 0) {
            fail(n["rotation"], p + ".rotation", "not a rotation (rows must be orthonormal, determinant +1)");
        }
        pose.t = vec3(required(n, p, "translation_mm"), p + ".translation_mm");
        return pose;
    }

    std::vector<cv::Point2d> corners(const YAML::Node& n, const std::string& path, const BoardSpec& b) const {
        const int nx = b.innerCornersX, ny = b.innerCornersY;
        if (!n.IsSequence() || static_cast<int>(n.size()) != ny) {
            fail(n, path,
                 "expected " + std::to_string(ny) + " rows of " + std::to_string(nx) +
                     " corners (the board's inner corners)" +
                     (n.IsSequence() ? ", got " + std::to_string(n.size()) + " rows" : ""));
        }
        std::vector<cv::Point2d> out;
        for (int y = 0; y < ny; ++y) {
            const std::string rp = path + "[" + std::to_string(y) + "]";
            const YAML::Node row = n[y];
            if (!row.IsSequence() || static_cast<int>(row.size()) != nx) {
                fail(row, rp,
                     "expected " + std::to_string(nx) + " corners" +
                         (row.IsSequence() ? ", got " + std::to_string(row.size()) : ""));
            }
            for (int x = 0; x < nx; ++x) {
                const std::vector<double> xy = reals(row[x], rp + "[" + std::to_string(x) + "]", 2);
                out.emplace_back(xy[0], xy[1]);
            }
        }
        return out;
    }

    static std::string join(const std::string& path, const std::string& key) {
        return path.empty() ? key : path + "." + key;
    }

  private:
    std::string name_;
};

bool samePose(const Pose& a, const Pose& b) {
    return cv::norm(a.R - b.R, cv::NORM_INF) < 1e-6 && cv::norm(a.t - b.t, cv::NORM_INF) < 1e-3;
}

void readBoardView(const Reader& rd, const YAML::Node& boards, const std::string& path, const char* key,
                   const BoardSpec& board, const Pose& expectedBoardToCamera, calib::CameraBoardView& v) {
    const std::string p = Reader::join(path, key);
    const YAML::Node n = rd.required(boards, path, key);
    rd.mapping(n, p, {"image", "rms_px", "board_to_camera", "corners_px", "corners_undistorted_px"});
    v.image = rd.string(rd.required(n, p, "image"), p + ".image");
    v.rmsPx = rd.real(rd.required(n, p, "rms_px"), p + ".rms_px");
    if (v.rmsPx < 0) rd.fail(n["rms_px"], p + ".rms_px", "must not be negative");
    v.boardToCamera = rd.pose(n, p, "board_to_camera");
    if (!samePose(v.boardToCamera, expectedBoardToCamera)) {
        rd.fail(n["board_to_camera"], p + ".board_to_camera",
                "does not equal world_to_camera * board_to_world (the file was edited inconsistently)");
    }
    v.cornersPx = rd.corners(rd.required(n, p, "corners_px"), p + ".corners_px", board);
    v.cornersUndistortedPx =
        rd.corners(rd.required(n, p, "corners_undistorted_px"), p + ".corners_undistorted_px", board);
}

// format, version, when and by what it was made.
void readHeader(const Reader& rd, const YAML::Node& root, calib::StationCalibration& cal) {
    const std::string format = rd.string(rd.required(root, "", "format"), "format");
    if (format != kCalibrationFormat) {
        rd.fail(root["format"], "format", "is '" + format + "', expected '" + kCalibrationFormat + "'");
    }
    const int version = rd.integer(rd.required(root, "", "version"), "version");
    if (version != kCalibrationVersion) {
        rd.fail(root["version"], "version",
                "unsupported version " + std::to_string(version) + " (this build reads " +
                    std::to_string(kCalibrationVersion) + ")");
    }
    cal.createdUtc = rd.string(rd.required(root, "", "created_utc"), "created_utc");
    cal.toolVersion = rd.string(rd.required(root, "", "tool_version"), "tool_version");
}

void readBoard(const Reader& rd, const YAML::Node& root, calib::StationCalibration& cal) {
    const YAML::Node b = rd.required(root, "", "board");
    rd.mapping(b, "board", {"inner_corners_x", "inner_corners_y", "square_mm", "margin_mm"});
    cal.board.innerCornersX = rd.integer(rd.required(b, "board", "inner_corners_x"), "board.inner_corners_x");
    cal.board.innerCornersY = rd.integer(rd.required(b, "board", "inner_corners_y"), "board.inner_corners_y");
    cal.board.squareMm = rd.real(rd.required(b, "board", "square_mm"), "board.square_mm");
    cal.board.marginMm = rd.real(rd.required(b, "board", "margin_mm"), "board.margin_mm");
    if (cal.board.innerCornersX < 3 || cal.board.innerCornersX > 100)
        rd.fail(b["inner_corners_x"], "board.inner_corners_x", "must be 3..100");
    if (cal.board.innerCornersY < 3 || cal.board.innerCornersY > 100)
        rd.fail(b["inner_corners_y"], "board.inner_corners_y", "must be 3..100");
    if (!(cal.board.squareMm > 0)) rd.fail(b["square_mm"], "board.square_mm", "must be positive");
    if (cal.board.marginMm < 0) rd.fail(b["margin_mm"], "board.margin_mm", "must not be negative");
}

// The heights the calibration was checked against, when it was.
void readPlantHeights(const Reader& rd, const YAML::Node& root, calib::StationCalibration& cal) {
    if (const YAML::Node ph = root["plant_heights"]; ph.IsDefined() && !ph.IsNull()) {
        rd.mapping(ph, "plant_heights", {"low_board_mm", "high_board_mm"});
        cal.givenLowHeightMm =
            rd.real(rd.required(ph, "plant_heights", "low_board_mm"), "plant_heights.low_board_mm");
        cal.givenHighHeightMm =
            rd.real(rd.required(ph, "plant_heights", "high_board_mm"), "plant_heights.high_board_mm");
    }
}

void readHighBoard(const Reader& rd, const YAML::Node& root, calib::StationCalibration& cal) {
    const YAML::Node hb = rd.required(root, "", "high_board");
    rd.mapping(hb, "high_board",
               {"board_to_world", "height_mm", "tilt_deg", "left_right_max_mm", "left_right_height_mm"});
    cal.highBoardToWorld = rd.pose(hb, "high_board", "board_to_world");
    cal.highBoardHeightMm = rd.real(rd.required(hb, "high_board", "height_mm"), "high_board.height_mm");
    if (!(cal.highBoardHeightMm > 0))
        rd.fail(hb["height_mm"], "high_board.height_mm", "must be above the low board (> 0)");
    cal.highBoardTiltDeg = rd.real(rd.required(hb, "high_board", "tilt_deg"), "high_board.tilt_deg");
    cal.highLeftRightMaxMm =
        rd.real(rd.required(hb, "high_board", "left_right_max_mm"), "high_board.left_right_max_mm");
    cal.highLeftRightHeightMm =
        rd.real(rd.required(hb, "high_board", "left_right_height_mm"), "high_board.left_right_height_mm");
}

void readWarnings(const Reader& rd, const YAML::Node& root, calib::StationCalibration& cal) {
    const YAML::Node w = rd.required(root, "", "warnings");
    if (!w.IsSequence()) rd.fail(w, "warnings", "expected a sequence of strings");
    for (size_t i = 0; i < w.size(); ++i)
        cal.warnings.push_back(rd.string(w[i], "warnings[" + std::to_string(i) + "]"));
}

// The intrinsics section of the camera at `p`, and the views they were fitted to.
void readIntrinsics(const Reader& rd, const YAML::Node& c, const std::string& p,
                    calib::CameraCalibration& cc) {
    Intrinsics& in = cc.intrinsics;
    const std::string ip = p + ".intrinsics";
    const YAML::Node i = rd.required(c, p, "intrinsics");
    rd.mapping(
        i, ip,
        {"source", "camera_matrix_px", "distortion", "rms_px", "k3_fixed", "views_used", "views_rejected"});
    cc.intrinsicsSource = rd.string(rd.required(i, ip, "source"), ip + ".source");
    if (cc.intrinsicsSource != "shots" && cc.intrinsicsSource != "config") {
        rd.fail(i["source"], ip + ".source", "must be 'shots' or 'config'");
    }
    const cv::Matx33d K = rd.matrix3(rd.required(i, ip, "camera_matrix_px"), ip + ".camera_matrix_px");
    if (K(0, 1) != 0 || K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1) {
        rd.fail(i["camera_matrix_px"], ip + ".camera_matrix_px",
                "must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
    }
    if (!(K(0, 0) > 0) || !(K(1, 1) > 0)) {
        rd.fail(i["camera_matrix_px"], ip + ".camera_matrix_px", "focal lengths fx, fy must be positive");
    }
    in.fxPx = K(0, 0);
    in.fyPx = K(1, 1);
    in.cxPx = K(0, 2);
    in.cyPx = K(1, 2);
    const std::vector<double> d = rd.reals(rd.required(i, ip, "distortion"), ip + ".distortion", 5);
    in.k1 = d[0];
    in.k2 = d[1];
    in.p1 = d[2];
    in.p2 = d[3];
    in.k3 = d[4];
    cc.intrinsicsRmsPx = rd.real(rd.required(i, ip, "rms_px"), ip + ".rms_px");
    cc.k3Fixed = rd.boolean(rd.required(i, ip, "k3_fixed"), ip + ".k3_fixed");
    if (const YAML::Node u = i["views_used"]; u.IsDefined() && !u.IsNull()) {
        if (!u.IsSequence()) rd.fail(u, ip + ".views_used", "expected a sequence of image names");
        for (size_t k = 0; k < u.size(); ++k)
            cc.viewsUsed.push_back(rd.string(u[k], ip + ".views_used[" + std::to_string(k) + "]"));
    }
    if (const YAML::Node r = i["views_rejected"]; r.IsDefined() && !r.IsNull()) {
        if (!r.IsSequence()) rd.fail(r, ip + ".views_rejected", "expected a sequence");
        for (size_t k = 0; k < r.size(); ++k) {
            const std::string rp = ip + ".views_rejected[" + std::to_string(k) + "]";
            rd.mapping(r[k], rp, {"image", "reason"});
            cc.viewsRejected.push_back({rd.string(rd.required(r[k], rp, "image"), rp + ".image"),
                                        rd.string(rd.required(r[k], rp, "reason"), rp + ".reason")});
        }
    }
}

void readCamera(const Reader& rd, const YAML::Node& cams, Side side, calib::StationCalibration& cal) {
    const std::string p = std::string("cameras.") + sideName(side);
    const YAML::Node c = rd.required(cams, "cameras", sideName(side));
    calib::CameraCalibration& cc = cal.cameras[static_cast<size_t>(sideIndex(side))];
    rd.mapping(
        c, p,
        {"image_width_px", "image_height_px", "intrinsics", "world_to_camera", "centre_world_mm", "boards"});
    Intrinsics& in = cc.intrinsics;
    in.imageSize.width = rd.integer(rd.required(c, p, "image_width_px"), p + ".image_width_px");
    in.imageSize.height = rd.integer(rd.required(c, p, "image_height_px"), p + ".image_height_px");
    if (in.imageSize.width <= 0) rd.fail(c["image_width_px"], p + ".image_width_px", "must be positive");
    if (in.imageSize.height <= 0) rd.fail(c["image_height_px"], p + ".image_height_px", "must be positive");
    readIntrinsics(rd, c, p, cc);
    cc.worldToCamera = rd.pose(c, p, "world_to_camera");
    const cv::Vec3d centre = rd.vec3(rd.required(c, p, "centre_world_mm"), p + ".centre_world_mm");
    if (cv::norm(centre - cc.worldToCamera.centreWorld()) > 1e-3) {
        rd.fail(c["centre_world_mm"], p + ".centre_world_mm", "does not match world_to_camera");
    }
    if (!(centre[2] > 0))
        rd.fail(c["centre_world_mm"], p + ".centre_world_mm",
                "the camera must be above the low board (z > 0)");

    const YAML::Node bs = rd.required(c, p, "boards");
    rd.mapping(bs, p + ".boards", {"low", "high"});
    readBoardView(rd, bs, p + ".boards", "low", cal.board, cc.worldToCamera.compose(calib::lowBoardToWorld()),
                  cc.low);
    readBoardView(rd, bs, p + ".boards", "high", cal.board, cc.worldToCamera.compose(cal.highBoardToWorld),
                  cc.high);
}

calib::StationCalibration parse(const Reader& rd, const YAML::Node& root) {
    calib::StationCalibration cal;
    rd.mapping(root, "(top level)",
               {"format", "version", "created_utc", "tool_version", "board", "plant_heights", "high_board",
                "station_rms_px", "warnings", "cameras"});
    readHeader(rd, root, cal);
    readBoard(rd, root, cal);
    readPlantHeights(rd, root, cal);
    readHighBoard(rd, root, cal);
    cal.stationRmsPx = rd.real(rd.required(root, "", "station_rms_px"), "station_rms_px");
    readWarnings(rd, root, cal);
    const YAML::Node cams = rd.required(root, "", "cameras");
    rd.mapping(cams, "cameras", {"left", "right"});
    for (Side side : {Side::Left, Side::Right}) readCamera(rd, cams, side, cal);
    return cal;
}

}  // namespace

std::string renderCalibrationYaml(const calib::StationCalibration& cal) {
    std::ostringstream o;
    const int nx = cal.board.innerCornersX;
    o << "# hotgauge calibration of the two-camera station (every field: docs/calibration.md).\n"
         "# Units are in the key names: _mm millimetres, _px pixels, _deg degrees.\n"
         "# World frame: origin at inner corner 0 of the low board (the inner corner of its black outer\n"
         "# corner square), x along the board's rows of "
      << nx
      << " corners, z up from the board towards the\n"
         "# cameras; the low board's surface is z = 0. A pose A_to_B maps X_B = rotation * X_A + "
         "translation_mm.\n"
         "# Board frame: origin at corner 0, x along the rows, y along the columns, z into the board.\n";
    o << "format: " << kCalibrationFormat << "\n";
    o << "version: " << kCalibrationVersion << "\n";
    o << "created_utc: " << quoted(cal.createdUtc) << "\n";
    o << "tool_version: " << quoted(cal.toolVersion) << "\n";
    o << "board:\n";
    o << "  inner_corners_x: " << cal.board.innerCornersX << "\n";
    o << "  inner_corners_y: " << cal.board.innerCornersY << "\n";
    o << "  square_mm: " << num(cal.board.squareMm) << "\n";
    o << "  margin_mm: " << num(cal.board.marginMm) << "\n";
    if (cal.givenLowHeightMm && cal.givenHighHeightMm) {
        o << "# The board surface heights as given in the plant's datum: world z = 0 is low_board_mm.\n";
        o << "plant_heights:\n";
        o << "  low_board_mm: " << num(*cal.givenLowHeightMm) << "\n";
        o << "  high_board_mm: " << num(*cal.givenHighHeightMm) << "\n";
    }
    o << "high_board:\n";
    writePose(o, "  ", "board_to_world", cal.highBoardToWorld,
              "X_world = R X_board + t (the low board's is fixed: diag(1, -1, -1), 0)");
    o << "  height_mm: " << num(cal.highBoardHeightMm) << "  # world z of the high board's centre\n";
    o << "  tilt_deg: " << num(cal.highBoardTiltDeg) << "  # angle between the two boards' normals\n";
    o << "  left_right_max_mm: " << num(cal.highLeftRightMaxMm)
      << "  # largest corner distance between the high board as located by each camera alone\n";
    o << "  left_right_height_mm: " << num(cal.highLeftRightHeightMm)
      << "  # its height by the right camera minus by the left\n";
    o << "station_rms_px: " << num(cal.stationRmsPx)
      << "  # joint fit of both cameras and the high board, four shots\n";
    o << "warnings:" << (cal.warnings.empty() ? " []" : "") << "\n";
    for (const std::string& w : cal.warnings) o << "  - " << quoted(w) << "\n";
    o << "cameras:\n";
    for (Side side : {Side::Left, Side::Right}) {
        const calib::CameraCalibration& c = cal.camera(side);
        const Intrinsics& in = c.intrinsics;
        o << "  " << sideName(side) << ":\n";
        o << "    image_width_px: " << in.imageSize.width << "\n";
        o << "    image_height_px: " << in.imageSize.height << "\n";
        o << "    intrinsics:\n";
        o << "      source: " << c.intrinsicsSource
          << "  # shots: cv::calibrateCamera on the intrinsics shots; config: given\n";
        o << "      camera_matrix_px: [[" << num(in.fxPx) << ", 0, " << num(in.cxPx) << "], [0, "
          << num(in.fyPx) << ", " << num(in.cyPx) << "], [0, 0, 1]]\n";
        o << "      distortion: [" << num(in.k1) << ", " << num(in.k2) << ", " << num(in.p1) << ", "
          << num(in.p2) << ", " << num(in.k3) << "]  # k1, k2, p1, p2, k3 (OpenCV model)\n";
        o << "      rms_px: " << num(c.intrinsicsRmsPx)
          << "  # cv::calibrateCamera reprojection RMS (0 from config)\n";
        o << "      k3_fixed: " << (c.k3Fixed ? "true" : "false") << "\n";
        o << "      views_used:" << (c.viewsUsed.empty() ? " []" : "") << "\n";
        for (const std::string& v : c.viewsUsed) o << "        - " << quoted(v) << "\n";
        o << "      views_rejected:" << (c.viewsRejected.empty() ? " []" : "") << "\n";
        for (const calib::RejectedView& v : c.viewsRejected) {
            o << "        - {image: " << quoted(v.name) << ", reason: " << quoted(v.reason) << "}\n";
        }
        writePose(o, "    ", "world_to_camera", c.worldToCamera, "X_camera = R X_world + t");
        o << "    centre_world_mm: " << vec3(c.centreWorldMm()) << "  # optical centre in the world frame\n";
        o << "    boards:\n";
        writeBoardView(o, "low", c.low, nx);
        writeBoardView(o, "high", c.high, nx);
    }
    return o.str();
}

CalibrationResult loadCalibrationString(const std::string& text, const std::string& name) {
    CalibrationResult res;
    try {
        const Reader rd(name);
        YAML::Node root;
        try {
            root = YAML::Load(text);
        } catch (const YAML::ParserException& e) {
            res.error = name + ":" + std::to_string(e.mark.line + 1) + ":" +
                        std::to_string(e.mark.column + 1) + ": not valid YAML: " + e.msg;
            return res;
        }
        if (!root.IsMap()) {
            res.error = name + ":1:1: (top level): expected a mapping (is this a hotgauge calibration file?)";
            return res;
        }
        res.calibration = std::make_shared<const calib::StationCalibration>(parse(rd, root));
    } catch (const Failure& f) {
        res.error = f.message;
    } catch (const std::exception& e) {
        res.error = name + ": cannot read the calibration: " + e.what();
    }
    return res;
}

CalibrationResult loadCalibrationFile(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) {
        CalibrationResult res;
        res.error = path + ": cannot open the calibration file";
        return res;
    }
    std::ostringstream ss;
    ss << f.rdbuf();
    if (f.bad()) {
        CalibrationResult res;
        res.error = path + ": read error";
        return res;
    }
    return loadCalibrationString(ss.str(), path);
}

}  // namespace hotgauge::config
