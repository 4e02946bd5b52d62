// The fusion study of docs/fusion.md over registered pairs: every method fuses each pair, the seven
// metrics are averaged per image (left, registered right, each fused result), each method is
// timed; the tables (laid out like the paper's Tables 1 and 2) and a figure of the band.
//
// Thread-bound: one study is fed by one thread (its fusers own FFTW plans and DWT pyramids).
#pragma once

#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "study/fusion_method.h"

namespace hotgauge::fusion {

inline constexpr int kStudyMetrics = 7;  // EN SD SF AG MI FMI SCD

// What the report says about how it was made (the study knows the rest).
struct StudyProvenance {
    std::string title;     // "# Fusion study: TITLE"
    std::string command;   // the command line that made it
    int skippedPairs = 0;  // pairs without a valid measurement, not registered
};

class FusionStudy {
  public:
    FusionStudy(cv::Size size, const FuserOptions& options);

    // One registered pair: the left image and the right one registered onto it, CV_32F grey
    // levels 0..255 of the study's size; bandCentrePx places the figure's band (the first pair's).
    // "" or why the pair could not be fused or measured.
    [[nodiscard]] std::string addPair(const cv::Mat& left, const cv::Mat& registeredRight,
                                      cv::Point2f bandCentrePx);

    [[nodiscard]] int pairs() const { return pairs_; }
    // metrics.csv: one row per image, the mean of each metric and the mean fusion time.
    [[nodiscard]] std::string metricsCsv() const;
    // report.md: Tables 1 and 2, the best value of each row in bold, and the figure's link.
    [[nodiscard]] std::string reportMarkdown(const StudyProvenance& p) const;
    // Left, registered right, FFT- and DWT16-fused band side by side, labelled (CV_8U).
    [[nodiscard]] const cv::Mat& figure() const { return figure_; }

  private:
    [[nodiscard]] int columns() const { return static_cast<int>(labels_.size()); }
    [[nodiscard]] double mean(int column, int metric) const;
    void drawFigure(const std::vector<cv::Mat>& images, cv::Point2f bandCentrePx);
    [[nodiscard]] std::string metricTable() const;
    [[nodiscard]] std::string timeTable() const;

    cv::Size size_;
    FuserOptions options_;
    std::vector<std::unique_ptr<Fuser>> fusers_;
    std::vector<cv::Mat> fused_, metricImages_;
    std::vector<std::string> labels_;  // left, registered right, then the methods
    std::vector<std::array<double, kStudyMetrics>> sums_;
    std::vector<double> timeMs_;  // per method, summed
    int pairs_ = 0;
    cv::Mat figure_;
};

}  // namespace hotgauge::fusion
