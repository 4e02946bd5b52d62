// The fusion study's accumulation over registered pairs and its report (docs/fusion.md).
#include "study/evaluate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <string_view>

#include "study/metrics.h"

namespace hotgauge::fusion {

namespace {

const char* const kMetricNames[kStudyMetrics] = {"EN", "SD", "SF", "AG", "MI", "FMI", "SCD"};

std::array<double, kStudyMetrics> metricValues(const FusionMetrics& m) {
    return {m.en, m.sd, m.sf, m.ag, m.mi, m.fmi, m.scd};
}

std::string fmt(double v, const char* f = "%.4f") {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

// Appends instead of "literal" + string: GCC 12 warns (-Wrestrict, a false positive) on the latter.
std::string bold(const std::string& v) {
    std::string s = "**";
    s += v;
    s += "**";
    return s;
}

std::string cat(std::initializer_list<std::string_view> parts) {
    std::string s;
    for (std::string_view p : parts) s += p;
    return s;
}

}  // namespace

FusionStudy::FusionStudy(cv::Size size, const FuserOptions& options) : size_(size), options_(options) {
    labels_ = {"Left", "Right (registered)"};
    for (FusionMethod m : kFusionMethods) {
        fusers_.push_back(std::make_unique<Fuser>(m, size, options));
        labels_.push_back(methodLabel(m));
    }
    // One output per method, allocated and first touched here: fuse() writes into it in place
    // (cv::Mat::create keeps a buffer of the right size), so Table 2 times the fusion alone,
    // not the allocation and page faults of a fresh 16 MB image per call.
    fused_.resize(fusers_.size());
    for (cv::Mat& out : fused_) out = cv::Mat::zeros(size, CV_32F);
    metricImages_.resize(labels_.size());
    sums_.assign(labels_.size(), std::array<double, kStudyMetrics>{});
    timeMs_.assign(fusers_.size(), 0.0);
}

std::string FusionStudy::addPair(const cv::Mat& left, const cv::Mat& registeredRight,
                                 cv::Point2f bandCentrePx) {
    toMetricImage(left, metricImages_[0]);
    toMetricImage(registeredRight, metricImages_[1]);
    for (size_t i = 0; i < fusers_.size(); ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        if (const std::string err = fusers_[i]->fuse(left, registeredRight, fused_[i]); !err.empty())
            return err;
        timeMs_[i] +=
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        toMetricImage(fused_[i], metricImages_[i + 2]);
    }
    for (size_t c = 0; c < metricImages_.size(); ++c) {
        FusionMetrics fm;
        if (const std::string err = fusionMetrics(metricImages_[0], metricImages_[1], metricImages_[c], fm);
            !err.empty())
            return err;
        const auto v = metricValues(fm);
        for (int i = 0; i < kStudyMetrics; ++i) sums_[c][static_cast<size_t>(i)] += v[static_cast<size_t>(i)];
    }
    if (figure_.empty()) drawFigure(metricImages_, bandCentrePx);
    ++pairs_;
    return {};
}

double FusionStudy::mean(int column, int metric) const {
    return sums_[static_cast<size_t>(column)][static_cast<size_t>(metric)] / pairs_;
}

void FusionStudy::drawFigure(const std::vector<cv::Mat>& images, cv::Point2f bandCentrePx) {
    // The band: a strip along the image rows around the board's middle point.
    const int bw = std::min(size_.width, 768), bh = std::min(size_.height, 256);
    cv::Rect band(static_cast<int>(bandCentrePx.x) - bw / 2, static_cast<int>(bandCentrePx.y) - bh / 2, bw,
                  bh);
    band.x = std::clamp(band.x, 0, size_.width - bw);
    band.y = std::clamp(band.y, 0, size_.height - bh);
    const int panels[4] = {0, 1, 2, columns() - 1};  // left, registered right, FFT, DWT16
    const int label = 28, gap = 8;
    figure_ = cv::Mat(bh + label, 4 * bw + 3 * gap, CV_8U, cv::Scalar(255));
    for (int p = 0; p < 4; ++p) {
        const cv::Rect dst(p * (bw + gap), label, bw, bh);
        images[static_cast<size_t>(panels[p])](band).copyTo(figure_(dst));
        cv::putText(figure_, labels_[static_cast<size_t>(panels[p])], cv::Point(dst.x + 4, 20),
                    cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0), 1, cv::LINE_AA);
    }
}

std::string FusionStudy::metricsCsv() const {
    std::string csv = "image,EN,SD,SF,AG,MI,FMI,SCD,fusion_ms\n";
    for (int c = 0; c < columns(); ++c) {
        csv += labels_[static_cast<size_t>(c)];
        for (int i = 0; i < kStudyMetrics; ++i) csv += ',', csv += fmt(mean(c, i), "%.6f");
        csv += ',';
        if (c >= 2) csv += fmt(timeMs_[static_cast<size_t>(c - 2)] / pairs_, "%.2f");
        csv += '\n';
    }
    return csv;
}

std::string FusionStudy::metricTable() const {
    std::string md = "## Table 1: no-reference metrics (mean over the pairs)\n\n|";
    for (const std::string& l : labels_) md += " | ", md += l;
    md += " |\n|---";
    for (int c = 0; c < columns(); ++c) md += "|---:";
    md += "|\n";
    for (int i = 0; i < kStudyMetrics; ++i) {
        int best = 0;
        for (int c = 1; c < columns(); ++c) {
            const double v = mean(c, i), bv = mean(best, i);
            if (std::isfinite(v) && (!std::isfinite(bv) || v > bv)) best = c;
        }
        md += std::string("| ") + kMetricNames[i];
        for (int c = 0; c < columns(); ++c) {
            const double x = mean(c, i);
            const std::string v = std::isfinite(x) ? fmt(x) : std::string("n/a");
            md += " | ";
            md += c == best ? bold(v) : v;
        }
        md += " |\n";
    }
    return md;
}

std::string FusionStudy::timeTable() const {
    std::string md = cat({"## Table 2: fusion time per registered pair (ms, this machine, ",
                          std::to_string(options_.fft.threads), " FFTW threads)\n\n| "});
    for (FusionMethod m : kFusionMethods) md += " | ", md += methodLabel(m);
    md += " |\n|---";
    for (size_t i = 0; i < fusers_.size(); ++i) md += "|---:";
    md += "|\n| time";
    const size_t fastest =
        static_cast<size_t>(std::min_element(timeMs_.begin(), timeMs_.end()) - timeMs_.begin());
    for (size_t i = 0; i < timeMs_.size(); ++i) {
        const std::string v = fmt(timeMs_[i] / pairs_, "%.1f");
        md += " | ";
        md += i == fastest ? bold(v) : v;
    }
    md += " |\n";
    return md;
}

std::string FusionStudy::reportMarkdown(const StudyProvenance& p) const {
    std::string md = cat({"# Fusion study: ", p.title, "\n\n"});
    md += cat(
        {"Made by `", p.command, "`: ", std::to_string(pairs_), " registered pair(s) of ",
         std::to_string(size_.width), "x", std::to_string(size_.height), " (", std::to_string(p.skippedPairs),
         " pair(s) without a valid measurement skipped); DWT with ", std::to_string(options_.dwtLevels),
         " levels, symmetric extension; FMI on pixels, 3x3 windows. Sources of every metric: the left image "
         "(A) and the registered right image (B). Higher is better for every metric; the best value of each "
         "row is in **bold**. SCD is n/a for an image equal to a source (corr2 of a constant).\n\n"});
    md += metricTable();
    md += "\n";
    md += timeTable();
    md += "\n![left, registered right, FFT- and DWT16-fused band](figure.png)\n";
    return md;
}

}  // namespace hotgauge::fusion
