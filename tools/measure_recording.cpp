// Offline measurement of a recording: pairs, engine, CSV, summary against truth.
#include "tools/measure_recording.h"

#include <cmath>
#include <cstdio>
#include <map>

#include "core/measure/pairing.h"
#include "io/atomic_file.h"
#include "io/measurement_csv.h"
#include "tools/progress.h"

namespace hotgauge::tools {

std::optional<Error> measureRecording(const measure::MeasurementEngine& engine, io::RecordingReader& reader,
                                      const RecordingRunOptions& options, const std::string& csvPath,
                                      RecordingSummary& s) {
    s = {};
    const auto left = io::pairingRefs(reader.stamps(Side::Left));
    const auto right = io::pairingRefs(reader.stamps(Side::Right));
    std::int64_t tol = options.toleranceNs > 0 ? options.toleranceNs : measure::halfMedianIntervalNs(left);
    if (tol <= 0)
        return Error{
            ErrorKind::Data,
            reader.dir() + ": too few left frames to find the frame period; give a pairing tolerance"};
    std::vector<measure::FramePair> pairs =
        measure::pairAll(left, right, tol, &s.unpairedLeft, &s.unpairedRight);
    if (options.maxPairs > 0 && static_cast<std::int64_t>(pairs.size()) > options.maxPairs)
        pairs.resize(static_cast<size_t>(options.maxPairs));
    std::map<std::int64_t, io::TruthRow> truth;
    for (const io::TruthRow& t : reader.truth()) truth[t.index] = t;

    const cv::Size sizes[2] = {engine.calibration().camera(Side::Left).intrinsics.imageSize,
                               engine.calibration().camera(Side::Right).intrinsics.imageSize};
    std::string csv = io::measurementCsvHeader();
    measure::TrackState track;
    double sum = 0, se = 0, sePlanar = 0;
    s.minMm = 1e300;
    s.maxMm = -1e300;
    Progress progress("measure");
    for (size_t k = 0; k < pairs.size(); ++k) {
        const measure::FramePair& p = pairs[k];
        cv::Mat frames[2];
        for (Side side : {Side::Left, Side::Right}) {
            const measure::StampRef& r = side == Side::Left ? p.left : p.right;
            cv::Mat& f = frames[sideIndex(side)];
            const std::string err = reader.readFrame(side, static_cast<size_t>(r.position), f);
            if (!err.empty()) return Error{ErrorKind::Data, err};
            if (f.size() != sizes[sideIndex(side)]) {
                char buf[256];
                std::snprintf(buf, sizeof buf,
                              "%s frame %lld is %dx%d but the calibration's %s camera is %dx%d",
                              sideName(side), static_cast<long long>(r.index), f.cols, f.rows, sideName(side),
                              sizes[sideIndex(side)].width, sizes[sideIndex(side)].height);
                return Error{ErrorKind::Data,
                             reader.dir() + ": " + buf + " (wrong calibration for this recording?)"};
            }
        }
        const measure::Measurement m = engine.measure(frames[0], frames[1], track);
        ++s.pairs;
        s.withBar += m.barPresent;
        if (!m.valid) ++s.invalidReasons[m.invalidReason.str()];
        if (m.valid) {
            ++s.valid;
            sum += m.diameterMm;
            s.minMm = std::min(s.minMm, m.diameterMm);
            s.maxMm = std::max(s.maxMm, m.diameterMm);
        }
        const auto t = truth.find(p.left.index);
        if (options.onPair)
            options.onPair(
                {p.left.index, p.right.index, p.skewNs(), &m, t != truth.end() ? &t->second : nullptr});
        if (t != truth.end()) {
            if (m.valid && !t->second.present) ++s.validWithoutBar;
            if (!m.valid && t->second.present) ++s.barWithoutValid;
            if (m.valid && t->second.present) {
                const double e = m.diameterMm - t->second.diameterMm;
                const double ep = m.diameterPlanarMm - t->second.diameterMm;
                se += e * e;
                sePlanar += ep * ep;
                s.maxErrorMm = std::max(s.maxErrorMm, std::abs(e));
                s.maxHeightErrorMm = std::max(s.maxHeightErrorMm, std::abs(m.heightMm - t->second.axisZMm));
                ++s.compared;
            }
        }
        csv += io::measurementCsvRow(p.left.monoNs, p.left.index, p.right.index, m);
        if (options.progress)
            progress.show("pairs", static_cast<long long>(k + 1), static_cast<long long>(pairs.size()),
                          std::to_string(s.valid) + " valid");
    }
    if (s.valid)
        s.meanMm = sum / static_cast<double>(s.valid);
    else
        s.minMm = s.maxMm = 0;
    if (s.compared) {
        s.rmsErrorMm = std::sqrt(se / static_cast<double>(s.compared));
        s.rmsPlanarErrorMm = std::sqrt(sePlanar / static_cast<double>(s.compared));
    }
    if (csvPath.empty()) return {};
    if (std::string err = io::writeFileAtomically(csvPath, csv); !err.empty())
        return Error{ErrorKind::CantCreate, std::move(err)};
    return {};
}

void printSummary(std::FILE* out, const RecordingSummary& s) {
    std::fprintf(out, "pairs %lld, valid %lld, with a bar %lld; unpaired frames: left %lld, right %lld\n",
                 static_cast<long long>(s.pairs), static_cast<long long>(s.valid),
                 static_cast<long long>(s.withBar), static_cast<long long>(s.unpairedLeft),
                 static_cast<long long>(s.unpairedRight));
    if (s.valid)
        std::fprintf(out, "diameter: mean %.3f mm, min %.3f mm, max %.3f mm\n", s.meanMm, s.minMm, s.maxMm);
    if (!s.invalidReasons.empty()) {
        std::fprintf(out, "not valid: %lld pairs:", static_cast<long long>(s.pairs - s.valid));
        for (const auto& [why, n] : s.invalidReasons)
            std::fprintf(out, " %lld %s;", static_cast<long long>(n), why.c_str());
        std::fprintf(out, "\n");
    }
    if (s.compared)
        std::fprintf(
            out,
            "against ground truth (%lld pairs): diameter error RMS %.3f mm, max %.3f mm; planar method RMS "
            "%.3f mm; height error max %.2f mm; valid without a bar %lld, bar but not valid %lld\n",
            static_cast<long long>(s.compared), s.rmsErrorMm, s.maxErrorMm, s.rmsPlanarErrorMm,
            s.maxHeightErrorMm, static_cast<long long>(s.validWithoutBar),
            static_cast<long long>(s.barWithoutValid));
}

}  // namespace hotgauge::tools
