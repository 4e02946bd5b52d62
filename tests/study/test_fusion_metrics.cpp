// Fusion metrics against the published TNO image 08 values (tests/data/tno08; tests/data/README.md
// says how each column was computed) and FMI's fast form against a direct transcription of
// the definition (every cell of Nelsen's joint PDF summed).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "study/fmi_kernel.h"
#include "study/metrics.h"

namespace hotgauge::fusion {
namespace {

namespace fs = std::filesystem;

const std::string kTno = std::string(HOTGAUGE_TEST_DATA_DIR) + "/tno08";

struct Published {
    double en, sd, sf, ag, mi, scd;
};

std::map<std::string, Published> readPublished() {
    std::map<std::string, Published> out;
    std::ifstream in(kTno + "/published_Metric_TNO_img08.csv");
    std::string line;
    while (std::getline(in, line)) {  // '#' provenance lines, the header, one row per method
        if (line.empty() || line[0] == '#' || line.rfind("method,", 0) == 0) continue;
        std::vector<std::string> f;
        std::stringstream ss(line);
        std::string x;
        while (std::getline(ss, x, ',')) f.push_back(x);
        if (f.size() < 7) continue;
        out[f[0]] = {std::stod(f[1]), std::stod(f[2]), std::stod(f[3]),
                     std::stod(f[4]), std::stod(f[5]), std::stod(f[6])};
    }
    return out;
}

class Tno08 : public ::testing::Test {
  protected:
    void SetUp() override {
        // Part of the repository (tests/data/README.md): missing means a broken checkout.
        ASSERT_TRUE(fs::is_regular_file(kTno + "/ir_08.pgm"))
            << kTno << " missing: restore tests/data from the repository";
        a_ = cv::imread(kTno + "/ir_08.pgm", cv::IMREAD_UNCHANGED);
        b_ = cv::imread(kTno + "/vi_08.pgm", cv::IMREAD_UNCHANGED);
        ASSERT_EQ(a_.type(), CV_8UC1);
        ASSERT_EQ(b_.size(), a_.size());
        published_ = readPublished();
        ASSERT_EQ(published_.count("SeAFusion"), 1u);
        ASSERT_EQ(published_.count("DenseFuse"), 1u);
    }
    cv::Mat fused(const std::string& method) const {
        return cv::imread(kTno + "/fused_" + method + "_08.pgm", cv::IMREAD_UNCHANGED);
    }
    cv::Mat a_, b_;
    std::map<std::string, Published> published_;
};

void expectRelative(double mine, double ref, double rel, const std::string& what) {
    EXPECT_LE(std::abs(mine - ref), rel * std::abs(ref))
        << what << ": ours " << mine << ", published " << ref;
}

TEST_F(Tno08, PublishedEnAgScdSfAndMi) {
    for (const std::string method : {"SeAFusion", "DenseFuse"}) {
        const cv::Mat f = fused(method);
        ASSERT_EQ(f.size(), a_.size()) << method;
        FusionMetrics m;
        ASSERT_EQ(fusionMetrics(a_, b_, f, m), "");
        const Published& p = published_[method];
        expectRelative(m.en, p.en, 1e-6, method + " EN");
        expectRelative(m.ag, p.ag, 1e-6, method + " AG");
        expectRelative(m.scd, p.scd, 1e-6, method + " SCD");
        expectRelative(m.sf, p.sf * 255.0, 1e-6, method + " SF (published on a [0,1] scale)");
        // The published joint histogram merges grey levels 254 and 255 (README): ~1e-3 apart.
        EXPECT_NEAR(m.mi, p.mi, 2e-3) << method << " MI";
        std::printf(
            "%s: EN %.10f (pub %.10f) AG %.10f (%.10f) SCD %.10f (%.10f) SF %.10f (%.10f) MI %.6f (%.6f) "
            "SD %.6f FMI %.6f\n",
            method.c_str(), m.en, p.en, m.ag, p.ag, m.scd, p.scd, m.sf, p.sf * 255, m.mi, p.mi, m.sd, m.fmi);
    }
}

TEST_F(Tno08, FmiKeepsItsValues) {
    // No FMI is published for this pair. These are the values of the previous, scalar Fast-FMI
    // (per-window two-pointer staircase, itself checked against the definition at 1e-9), pinned
    // so that a restructuring of the sums cannot move them (the lane code gives them to 1e-15).
    struct Pin {
        const char* method;
        double pixels, gradient;
    };
    for (const Pin& pin : {Pin{"SeAFusion", 0.532072981114415, 0.488098062941806},
                           Pin{"DenseFuse", 0.580607245070080, 0.549509203462593}}) {
        const cv::Mat f = fused(pin.method);
        EXPECT_NEAR(featureMutualInformation(a_, b_, f, FmiFeature::Pixels), pin.pixels, 1e-12) << pin.method;
        EXPECT_NEAR(featureMutualInformation(a_, b_, f, FmiFeature::Gradient), pin.gradient, 1e-12)
            << pin.method;
    }
}

TEST_F(Tno08, StandardDeviationIsThePopulationOne) {
    // The published SD column is not a standard deviation (README); compare with OpenCV's.
    const cv::Mat f = fused("SeAFusion");
    cv::Scalar mean, sd;
    cv::meanStdDev(f, mean, sd);
    EXPECT_NEAR(standardDeviation(f), sd[0], 1e-9);
}

// ---- FMI: the definition summed cell by cell, in the plainest form (the reference).
double directWindow(const std::vector<double>& xs, const std::vector<double>& xf) {
    const int l = static_cast<int>(xs.size());
    if (xs == xf) return 1.0;
    auto norm = [&](const std::vector<double>& v) {
        const double mn = *std::min_element(v.begin(), v.end()), mx = *std::max_element(v.begin(), v.end());
        std::vector<double> o(v.size());
        double s = 0;
        for (size_t i = 0; i < v.size(); ++i) o[i] = mx == mn ? 1.0 : (v[i] - mn) / (mx - mn), s += o[i];
        for (double& x : o) x /= s;
        return o;
    };
    const std::vector<double> a = norm(xs), f = norm(xf);
    std::vector<double> A(l), F(l);
    double ca = 0, cf = 0;
    for (int i = 0; i < l; ++i) ca += a[i], cf += f[i], A[i] = ca, F[i] = cf;
    double num = 0, saa = 0, sff = 0;
    for (int i = 0; i < l; ++i) {
        const double u = a[i] - 1.0 / l, v = f[i] - 1.0 / l;
        num += u * v, saa += u * u, sff += v * v;
    }
    const double c = num == 0 ? 0 : num / std::sqrt(saa * sff);
    auto sdOf = [&](const std::vector<double>& p) {
        double e = 0, e2 = 0;
        for (int i = 0; i < l; ++i) e += (i + 1) * p[i], e2 += (i + 1.0) * (i + 1.0) * p[i];
        return std::sqrt(std::max(0.0, e2 - e * e));
    };
    const double sa = sdOf(a), sf = sdOf(f);
    auto up = [](double x, double y) { return std::min(x, y); };
    auto lo = [](double x, double y) { return std::max(x + y - 1.0, 0.0); };
    auto bound = [&](bool u, double x, double y) { return u ? up(x, y) : lo(x, y); };
    const bool upper = c >= 0;
    double mix = 0;
    if (!(upper && c == 0) && sa > 1e-12 && sf > 1e-12) {
        double cov = 0;
        for (int i = 0; i < l; ++i)
            for (int j = 0; j < l; ++j) cov += bound(upper, F[i], A[j]) - F[i] * A[j];
        mix = c / (cov / (sf * sa));
    }
    double h = 0;
    for (int i = 0; i < l; ++i)
        for (int j = 0; j < l; ++j) {
            const double Fi = F[i], Fm = i ? F[i - 1] : 0, Aj = A[j], Am = j ? A[j - 1] : 0;
            const double mass =
                bound(upper, Fi, Aj) - bound(upper, Fm, Aj) - bound(upper, Fi, Am) + bound(upper, Fm, Am);
            const double p = mix * mass + (1 - mix) * f[i] * a[j];
            if (std::abs(p) > 1e-300) h += -p * std::log2(std::abs(p));
        }
    double ha = 0, hf = 0;
    for (int i = 0; i < l; ++i) {
        if (a[i] > 0) ha -= a[i] * std::log2(a[i]);
        if (f[i] > 0) hf -= f[i] * std::log2(f[i]);
    }
    const double mi = ha + hf - h;
    return std::abs(mi) < 1e-300 ? 0.0 : 2 * mi / (ha + hf);
}

double directFmi(const cv::Mat& a, const cv::Mat& b, const cv::Mat& f, bool gradient, int window = 3) {
    auto feat = [&](const cv::Mat& m) {
        cv::Mat o(m.size(), CV_64F);
        for (int r = 0; r < m.rows; ++r)
            for (int c = 0; c < m.cols; ++c) {
                const auto at = [&](int cc) { return static_cast<double>(m.at<std::uint8_t>(r, cc)); };
                if (!gradient)
                    o.at<double>(r, c) = at(c);
                else if (c == 0)
                    o.at<double>(r, c) = at(1) - at(0);
                else if (c == m.cols - 1)
                    o.at<double>(r, c) = at(c) - at(c - 1);
                else
                    o.at<double>(r, c) = 0.5 * (at(c + 1) - at(c - 1));
            }
        return o;
    };
    const cv::Mat fa = feat(a), fb = feat(b), ff = feat(f);
    const int w = window / 2;
    double s = 0;
    int n = 0;
    for (int p = w; p + w < a.rows; ++p)
        for (int q = w; q + w < a.cols; ++q) {
            std::vector<double> wa, wb, wf;
            for (int dc = -w; dc <= w; ++dc)
                for (int dr = -w; dr <= w; ++dr) {
                    wa.push_back(fa.at<double>(p + dr, q + dc));
                    wb.push_back(fb.at<double>(p + dr, q + dc));
                    wf.push_back(ff.at<double>(p + dr, q + dc));
                }
            s += 0.5 * (directWindow(wa, wf) + directWindow(wb, wf));
            ++n;
        }
    return s / n;
}

// Every build of FMI's window kernel that runs on this CPU (AVX-512, AVX2, baseline here).
std::vector<const detail::FmiKernel*> kernelsHere() {
    std::vector<const detail::FmiKernel*> out;
    for (const detail::FmiKernel& k : detail::fmiKernels())
        if (k.runsHere()) out.push_back(&k);
    return out;
}

TEST(Fmi, TheWidestKernelThatRunsHereIsUsed) {
    const auto here = kernelsHere();
    ASSERT_FALSE(here.empty());
    EXPECT_EQ(&detail::fmiKernel(), here.front());
    EXPECT_STREQ(detail::fmiKernels().back().isa, "baseline");  // always built, always runs
    EXPECT_TRUE(detail::fmiKernels().back().runsHere());
    for (const detail::FmiKernel* k : here)
        std::printf("FMI kernel runs here: %s (%d lanes)\n", k->isa, k->lanes);
}

TEST(Fmi, FastFormEqualsTheCellByCellDefinition) {
    cv::RNG rng(7);
    cv::Mat a(23, 19, CV_8U), b(23, 19, CV_8U), f(23, 19, CV_8U);
    rng.fill(a, cv::RNG::UNIFORM, 0, 256);
    rng.fill(b, cv::RNG::UNIFORM, 0, 256);
    // The fused image shares structure with both, and has flat and equal patches.
    cv::addWeighted(a, 0.5, b, 0.5, 0, f);
    f(cv::Rect(2, 2, 6, 6)).setTo(40);
    a(cv::Rect(2, 2, 6, 6)).setTo(90);
    f(cv::Rect(10, 12, 5, 5)).copyTo(b(cv::Rect(10, 12, 5, 5)));
    for (bool gradient : {false, true}) {
        const FmiFeature feature = gradient ? FmiFeature::Gradient : FmiFeature::Pixels;
        const double direct = directFmi(a, b, f, gradient);
        EXPECT_NEAR(featureMutualInformation(a, b, f, feature), direct, 1e-9)
            << (gradient ? "gradient" : "pixels");
        for (const detail::FmiKernel* k : kernelsHere()) {
            const double fast = detail::featureMutualInformationWith(*k, a, b, f, feature, 3);
            EXPECT_NEAR(fast, direct, 1e-9) << k->isa << (gradient ? " gradient" : " pixels");
            EXPECT_GT(fast, 0.0);
            EXPECT_LT(fast, 1.0);
        }
    }
}

// Structured scenes: saturated (0 and 255) and flat regions, binary edges, a fused image equal
// to a source in parts, widths that are no multiple of the lanes, and the larger windows; every
// kernel build that runs here, each against the definition and all against each other.
TEST(Fmi, FastFormEqualsTheDefinitionOnStructuredImages) {
    cv::RNG rng(23);
    struct Case {
        int rows, cols, window;
    };
    for (const Case c :
         {Case{21, 29, 3}, Case{9, 11, 3}, Case{3, 3, 3}, Case{14, 17, 5}, Case{12, 15, 7}, Case{5, 9, 1}}) {
        cv::Mat a(c.rows, c.cols, CV_8U), b(c.rows, c.cols, CV_8U), f(c.rows, c.cols, CV_8U);
        rng.fill(a, cv::RNG::UNIFORM, 0, 256);
        rng.fill(b, cv::RNG::UNIFORM, 0, 4);                   // few grey levels: many ties in the CDFs
        a(cv::Rect(0, 0, c.cols / 2, c.rows / 2)).setTo(255);  // saturated
        b(cv::Rect(c.cols / 3, 0, c.cols / 3 + 1, c.rows)).setTo(0);             // saturated dark
        cv::threshold(a, f, 127, 255, cv::THRESH_BINARY);                        // binary edges
        f(cv::Rect(0, c.rows / 2, c.cols / 2, c.rows - c.rows / 2)).setTo(128);  // flat
        a(cv::Rect(c.cols / 2, c.rows / 2, c.cols - c.cols / 2, c.rows - c.rows / 2))
            .copyTo(
                f(cv::Rect(c.cols / 2, c.rows / 2, c.cols - c.cols / 2, c.rows - c.rows / 2)));  // equal to A
        for (bool gradient : {false, true}) {
            const FmiFeature feature = gradient ? FmiFeature::Gradient : FmiFeature::Pixels;
            const std::string what = std::to_string(c.rows) + "x" + std::to_string(c.cols) + " window " +
                                     std::to_string(c.window) + (gradient ? " gradient" : " pixels");
            const double direct = directFmi(a, b, f, gradient, c.window);
            // Every flavour of degenerate window at once: all three images flat.
            const cv::Mat flat(c.rows, c.cols, CV_8U, cv::Scalar(255)),
                flat2(c.rows, c.cols, CV_8U, cv::Scalar(3));
            const double directFlat = directFmi(flat, flat2, flat2, gradient, c.window);
            const double widest = featureMutualInformation(a, b, f, feature, c.window);
            for (const detail::FmiKernel* k : kernelsHere()) {
                const double fast = detail::featureMutualInformationWith(*k, a, b, f, feature, c.window);
                EXPECT_NEAR(fast, direct, 1e-9) << what << ' ' << k->isa;
                EXPECT_NEAR(fast, widest, 1e-13) << what << ' ' << k->isa;  // the same sums, other lanes
                EXPECT_NEAR(detail::featureMutualInformationWith(*k, flat, flat2, flat2, feature, c.window),
                            directFlat, 1e-9)
                    << what << " flat " << k->isa;
            }
        }
    }
}

// Camera-like images: a few grey levels of noise on smooth ground, so most window blocks have
// entries within 31 of each other (the AVX-512 build then takes log2 d from registers) and some,
// at the step and at the chosen spikes, 31 and 32 apart (the boundary of that path).
TEST(Fmi, FastFormEqualsTheDefinitionOnLowNoiseImages) {
    cv::RNG rng(41);
    cv::Mat a(19, 37, CV_8U), b(19, 37, CV_8U), f(19, 37, CV_8U);
    for (cv::Mat* m : {&a, &b, &f}) {
        rng.fill(*m, cv::RNG::UNIFORM, 60, 68);
        (*m)(cv::Rect(20, 0, 17, 19)) += 120;  // a step: large ranges across it
    }
    // Every window over these two spikes spans exactly 32 and 31 grey levels.
    a(cv::Rect(2, 3, 5, 5)).setTo(60);
    a.at<std::uint8_t>(5, 4) = 60 + 32;
    b(cv::Rect(9, 7, 5, 5)).setTo(60);
    b.at<std::uint8_t>(9, 11) = 60 + 31;
    f(cv::Rect(5, 10, 5, 5)).setTo(70);
    f.at<std::uint8_t>(12, 7) = 70 + 32;
    for (bool gradient : {false, true}) {
        const FmiFeature feature = gradient ? FmiFeature::Gradient : FmiFeature::Pixels;
        const double direct = directFmi(a, b, f, gradient);
        const double widest = featureMutualInformation(a, b, f, feature);
        for (const detail::FmiKernel* k : kernelsHere()) {
            const double fast = detail::featureMutualInformationWith(*k, a, b, f, feature, 3);
            EXPECT_NEAR(fast, direct, 1e-9) << k->isa << (gradient ? " gradient" : " pixels");
            EXPECT_NEAR(fast, widest, 1e-13) << k->isa << (gradient ? " gradient" : " pixels");
        }
    }
}

// The bounds of fast_log2.h, for every build that runs here: log2 within 4e-16 + 2.5e-16 |log2 x|
// (the last term: rounding the final additions), log2 |x / y| within 6e-16 + 2.5e-16 |log2 |x/y||
// (the quotient's rounding on top), both against long double.
TEST(Fmi, EveryBuildsLog2IsWithinItsStatedBound) {
    auto bound = [](long double ref, double extra) {
        return 4e-16 + extra + 2.5e-16 * std::abs(static_cast<double>(ref));
    };
    for (const detail::FmiKernel* k : kernelsHere()) {
        cv::RNG rng(5);
        double worst = 0, worstQ = 0;  // in units of the bound
        for (int i = 0; i < 200000; ++i) {
            // log-uniform over 1e-300 .. 1e300, and the ratios of integers FMI's cells produce
            const double x = i % 2 ? std::exp(rng.uniform(-690.0, 690.0)) : rng.uniform(1, 1 << 20) / 1040.0;
            const long double ref = std::log2(static_cast<long double>(x));
            worst = std::max(worst, static_cast<double>(std::abs(k->log2(x) - ref)) / bound(ref, 0));
            // a cell's x = mix m + keep dd (either sign) against g dd, g = keep of either sign
            const double mass = rng.uniform(0, 1 << 20), dd = rng.uniform(1, 1 << 20),
                         mix = rng.uniform(-1.5, 1.5);
            const double keep = 1 - mix, num = mix * mass + keep * dd, den = keep * dd;
            if (num == 0 || den == 0) continue;
            const long double refQ = std::log2(std::abs(static_cast<long double>(num) / den));
            const double errQ = static_cast<double>(std::abs(k->log2Quotient(num, den) - refQ));
            worstQ = std::max(worstQ, errQ / bound(refQ, 2e-16));
        }
        EXPECT_LT(worst, 1.0) << k->isa;
        EXPECT_LT(worstQ, 1.0) << k->isa;
        std::printf("%s: log2 error at most %.2f, log2 |x/y| %.2f of the bound\n", k->isa, worst, worstQ);
        for (double x : {1.0, 2.0, 0.5, 1024.0, 1.0 + 0x1p-52, 1.0 - 0x1p-53, 1.4142135623730951,
                         0.70710678118654746, 1.0625, 1.9999999999999998, 0x1p-1022, 1e300}) {
            const long double ref = std::log2(static_cast<long double>(x));
            EXPECT_NEAR(k->log2(x), static_cast<double>(ref), bound(ref, 0)) << k->isa << ' ' << x;
            EXPECT_NEAR(k->log2Quotient(-3 * x, -3.0), static_cast<double>(ref), bound(ref, 2e-16))
                << k->isa << ' ' << x;
        }
    }
}

TEST(Fmi, AFusedImageEqualToBothSourcesScoresOne) {
    cv::Mat a(16, 16, CV_8U);
    cv::randu(a, 0, 256);
    EXPECT_DOUBLE_EQ(featureMutualInformation(a, a, a), 1.0);
}

TEST(Metrics, SmallHandComputedCases) {
    // 2x3 image [[0 2 4], [6 8 10]].
    cv::Mat f = (cv::Mat_<std::uint8_t>(2, 3) << 0, 2, 4, 6, 8, 10);
    EXPECT_NEAR(entropyBits(f), std::log2(6.0), 1e-12);
    EXPECT_NEAR(standardDeviation(f), std::sqrt(35.0 / 3.0), 1e-12);
    // RF^2 = 4*4/(2*2) = 4, CF^2 = 36*3/(1*3) = 36.
    EXPECT_NEAR(spatialFrequency(f), std::sqrt(40.0), 1e-12);
    // gx = 2 everywhere, gy = 6 everywhere: 6 * sqrt((4 + 36)/2) / (1 * 2).
    EXPECT_NEAR(averageGradient(f), 6.0 * std::sqrt(20.0) / 2.0, 1e-12);
    cv::Mat zeros = cv::Mat::zeros(2, 3, CV_8U);
    EXPECT_NEAR(mutualInformation(f, zeros, f), std::log2(6.0), 1e-12);
    FusionMetrics m;
    EXPECT_NE(fusionMetrics(f, f, f, m), "") << "2x3 is smaller than an FMI window";
}

}  // namespace
}  // namespace hotgauge::fusion
