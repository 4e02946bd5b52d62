// Daubechies DWT against the published filters and PyWavelets' vectors (tests/data/daubechies.txt),
// against PyWavelets itself (python3-pywt, run live), and DWT fusion's rule and reconstruction.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "study/dwt.h"
#include "study/dwt_fusion.h"
#include "tests/support/tool_run.h"

namespace hotgauge::fusion {
namespace {

namespace fs = std::filesystem;

const std::string kVectors = std::string(HOTGAUGE_TEST_DATA_DIR) + "/daubechies.txt";
constexpr double kTol = 1e-9;

std::vector<double> parseList(const std::string& s) {
    std::vector<double> v;
    std::string t;
    for (char ch : s) t += (ch == '[' || ch == ']' || ch == ',') ? ' ' : ch;
    std::istringstream in(t);
    double x;
    while (in >> x) v.push_back(x);
    return v;
}

std::optional<Wavelet> waveletNamed(const std::string& n) {
    if (n == "db1") return Wavelet::Db1;
    if (n == "db2") return Wavelet::Db2;
    if (n == "db8") return Wavelet::Db8;
    return std::nullopt;
}

std::optional<DwtBoundary> modeNamed(const std::string& n) {
    if (n == "symmetric") return DwtBoundary::Symmetric;
    if (n == "periodization") return DwtBoundary::Periodization;
    return std::nullopt;  // PyWavelets' "periodic" and "zero" are not implemented here
}

cv::Mat matOf(const std::vector<double>& v, int rows) {
    cv::Mat m(rows, static_cast<int>(v.size()) / rows, CV_64F);
    std::copy(v.begin(), v.end(), m.ptr<double>(0));
    return m;
}

double maxAbsDiff(const cv::Mat& a, const cv::Mat& b) {
    EXPECT_EQ(a.size(), b.size());
    if (a.size() != b.size()) return 1e300;
    return cv::norm(a, b, cv::NORM_INF);
}

class DaubechiesFile : public ::testing::Test {
  protected:
    void SetUp() override {
        // Part of the repository (tests/data/README.md): missing means a broken checkout.
        ASSERT_TRUE(fs::is_regular_file(kVectors))
            << kVectors << " missing: restore tests/data from the repository";
    }
};

TEST_F(DaubechiesFile, FiltersMatchThePublishedCoefficients) {
    std::ifstream in(kVectors);
    std::string line;
    int checked = 0;
    while (std::getline(in, line)) {
        const size_t eq = line.find(" = [");
        if (line.rfind("db", 0) != 0 || eq == std::string::npos || line.find("_") == std::string::npos)
            continue;
        const std::string name = line.substr(0, line.find('_'));
        const std::string which = line.substr(line.find('_') + 1, eq - line.find('_') - 1);
        const auto w = waveletNamed(name);
        ASSERT_TRUE(w) << line;
        const WaveletFilters f = waveletFilters(*w);
        const std::vector<double> v = parseList(line.substr(eq + 3));
        ASSERT_EQ(static_cast<int>(v.size()), f.taps) << line;
        const double* mine = which == "dec_lo"   ? f.decLo
                             : which == "dec_hi" ? f.decHi
                             : which == "rec_lo" ? f.recLo
                                                 : f.recHi;
        for (int i = 0; i < f.taps; ++i)
            EXPECT_NEAR(mine[i], v[static_cast<size_t>(i)], 1e-15) << line << " [" << i << "]";
        ++checked;
    }
    EXPECT_EQ(checked, 12);
}

TEST_F(DaubechiesFile, OneDimensionalVectorsForwardAndInverse) {
    std::ifstream in(kVectors);
    std::string line;
    std::vector<double> x;
    int checked = 0;
    std::map<std::string, std::vector<double>> cA;  // key: "db2 symmetric"
    while (std::getline(in, line)) {
        if (line.rfind("# input x", 0) == 0) {
            x = parseList(line.substr(line.find(": [") + 1));
            continue;
        }
        if (line.rfind("db", 0) != 0 || line.find(" mode=") == std::string::npos) continue;
        std::istringstream s(line);
        std::string name, mode, len, band;
        s >> name >> mode >> len >> band;
        mode = mode.substr(5);
        const auto w = waveletNamed(name);
        const auto b = modeNamed(mode);
        if (!w || !b) continue;
        const std::vector<double> ref =
            parseList(band.substr(3) + line.substr(line.find(band) + band.size()));
        std::vector<double> a, d;
        dwt1d(x, *w, *b, a, d);
        const std::vector<double>& mine = band.rfind("cA", 0) == 0 ? a : d;
        ASSERT_EQ(mine.size(), ref.size()) << line;
        for (size_t i = 0; i < ref.size(); ++i)
            EXPECT_NEAR(mine[i], ref[i], kTol) << line << " [" << i << "]";
        // Inverse from the published coefficients gives the input back.
        if (band.rfind("cA", 0) == 0) {
            cA[name + mode] = ref;
        } else {
            std::vector<double> back;
            idwt1d(cA[name + mode], ref, *w, *b, back);
            ASSERT_GE(back.size(), x.size());
            for (size_t i = 0; i < x.size(); ++i)
                EXPECT_NEAR(back[i], x[i], kTol) << line << " inverse [" << i << "]";
        }
        ++checked;
    }
    EXPECT_EQ(checked, 24);  // 2 inputs x 3 wavelets x 2 modes x (cA, cD)
}

TEST_F(DaubechiesFile, TwoDimensionalVectorsForwardAndInverse) {
    std::ifstream in(kVectors);
    std::string line;
    cv::Mat X;
    std::map<std::string, Dwt2Bands> ref;
    while (std::getline(in, line)) {
        if (line.rfind("# 2-D input", 0) == 0) X = matOf(parseList(line.substr(line.find("rows:") + 5)), 8);
        if (line.rfind("dwt2 ", 0) != 0) continue;
        std::istringstream s(line);
        std::string tag, name, mode, band;
        s >> tag >> name >> mode >> band;
        Dwt2Bands& r = ref[name + " " + mode];
        cv::Mat m = matOf(parseList(line.substr(line.find("= ") + 2)), 4);
        (band == "cA" ? r.cA : band == "cH" ? r.cH : band == "cV" ? r.cV : r.cD) = m;
    }
    ASSERT_FALSE(X.empty());
    ASSERT_EQ(ref.size(), 2u);
    for (auto& [key, r] : ref) {
        const Wavelet w = *waveletNamed(key.substr(0, 3));
        Dwt2Bands mine;
        dwt2(X, w, DwtBoundary::Periodization, mine);
        EXPECT_LE(maxAbsDiff(mine.cA, r.cA), 1e-9) << key << " cA";
        EXPECT_LE(maxAbsDiff(mine.cH, r.cH), 1e-9) << key << " cH";
        EXPECT_LE(maxAbsDiff(mine.cV, r.cV), 1e-9) << key << " cV";
        EXPECT_LE(maxAbsDiff(mine.cD, r.cD), 1e-9) << key << " cD";
        cv::Mat back;
        idwt2(r, w, DwtBoundary::Periodization, back);
        // The file prints 12 significant digits for 2-D bands: the round trip holds to that.
        EXPECT_LE(maxAbsDiff(back, X), 1e-9) << key << " inverse";
    }
}

// ---- PyWavelets itself (python3-pywt), on odd lengths and sizes the file does not cover.
constexpr const char* kPython = "/usr/bin/python3";

// Deterministic inputs, written the same way in C++ and in the script.
double sample1(int i) { return ((i * i * 7 + 3 * i) % 23) / 3.0 - 2.5; }
double sample2(int r, int c) { return ((r * r * 5 + c * c * 3 + r * c + 7 * c) % 31) * 0.25; }

const char* kScript = R"PY(
import warnings, pywt, numpy as np
warnings.simplefilter('ignore')  # 'level too high' for db8 on a 37x29 image is expected
np.set_printoptions(precision=17)
def out(tag, a):
    print(tag, ' '.join(repr(float(v)) for v in np.ravel(a)))
x = np.array([((i*i*7 + 3*i) % 23)/3.0 - 2.5 for i in range(37)])
X = np.array([[((r*r*5 + c*c*3 + r*c + 7*c) % 31)*0.25 for c in range(10)] for r in range(13)])
c1 = np.array([np.sin(0.3*i) for i in range(21)]); c2 = np.array([np.cos(0.7*i) for i in range(21)])
for w in ['db1', 'db2', 'db8']:
    for m in ['symmetric', 'periodization']:
        a, d = pywt.dwt(x, w, mode=m); out(w+m+'cA', a); out(w+m+'cD', d)
        out(w+m+'idwt', pywt.idwt(c1, c2, w, mode=m))
        A, (H, V, D) = pywt.dwt2(X, w, mode=m)
        print(w+m+'shape', A.shape[0], A.shape[1])
        out(w+m+'A', A); out(w+m+'H', H); out(w+m+'V', V); out(w+m+'D', D)
        out(w+m+'idwt2', pywt.idwt2((A*0.5, (H, V*2.0, D)), w, mode=m))
# DWT fusion as the paper describes it, on PyWavelets' multilevel transform.
# (the sine terms keep coefficient magnitudes apart: a tie decided differently in float and
# double would flip a choice)
B = np.array([[((r*3 + c*c*2 + 5*r*c) % 17)*0.5 + 0.1*np.cos(0.23*r*c + 0.5*c) for c in range(29)] for r in range(37)])
A2 = np.array([[((r*r + c*7 + 2*r*c) % 19)*0.4 + 0.1*np.sin(0.37*r + 0.11*c*c) for c in range(29)] for r in range(37)])
for w in ['db1', 'db2', 'db8']:
    ca = pywt.wavedec2(A2, w, mode='symmetric', level=3); cb = pywt.wavedec2(B, w, mode='symmetric', level=3)
    f = [(ca[0] + cb[0]) / 2] + [tuple(np.where(np.abs(y) > np.abs(x), y, x) for x, y in zip(da, db)) for da, db in zip(ca[1:], cb[1:])]
    out(w+'fused', pywt.waverec2(f, w, mode='symmetric')[:37, :29])
)PY";

class PyWavelets : public ::testing::Test {
  protected:
    void SetUp() override {
        if (std::system((std::string(kPython) + " -c 'import pywt' >/dev/null 2>&1").c_str()) != 0)
            GTEST_SKIP() << "python3-pywt not installed (scripts/install-deps)";
        const std::string base = ::testing::TempDir() + "hotgauge_pywt_" +
                                 ::testing::UnitTest::GetInstance()->current_test_info()->name();
        std::ofstream(base + ".py") << kScript;
        ASSERT_EQ(std::system((std::string(kPython) + " " + base + ".py > " + base + ".txt").c_str()), 0);
        std::ifstream in(base + ".txt");
        std::string line;
        while (std::getline(in, line)) {
            const size_t sp = line.find(' ');
            ref_[line.substr(0, sp)] = parseList(line.substr(sp + 1));
        }
    }
    std::map<std::string, std::vector<double>> ref_;
};

void expectNear(const std::vector<double>& mine, const std::vector<double>& ref, double tol,
                const std::string& what) {
    ASSERT_EQ(mine.size(), ref.size()) << what;
    double worst = 0;
    for (size_t i = 0; i < ref.size(); ++i) worst = std::max(worst, std::abs(mine[i] - ref[i]));
    EXPECT_LE(worst, tol) << what;
}

std::vector<double> flat(const cv::Mat& m) {
    cv::Mat c = m.isContinuous() ? m : m.clone();
    cv::Mat d;
    c.convertTo(d, CV_64F);
    return std::vector<double>(d.ptr<double>(0), d.ptr<double>(0) + d.total());
}

TEST_F(PyWavelets, OneAndTwoDimensionalForwardAndInverseOnOddSizes) {
    std::vector<double> x(37), c1(21), c2(21);
    for (int i = 0; i < 37; ++i) x[static_cast<size_t>(i)] = sample1(i);
    for (int i = 0; i < 21; ++i)
        c1[static_cast<size_t>(i)] = std::sin(0.3 * i), c2[static_cast<size_t>(i)] = std::cos(0.7 * i);
    cv::Mat X(13, 10, CV_64F);
    for (int r = 0; r < 13; ++r)
        for (int c = 0; c < 10; ++c) X.at<double>(r, c) = sample2(r, c);
    int cases = 0;
    for (Wavelet w : {Wavelet::Db1, Wavelet::Db2, Wavelet::Db8})
        for (DwtBoundary b : {DwtBoundary::Symmetric, DwtBoundary::Periodization}) {
            const std::string key =
                std::string(waveletName(w)) + (b == DwtBoundary::Symmetric ? "symmetric" : "periodization");
            std::vector<double> a, d, back;
            dwt1d(x, w, b, a, d);
            expectNear(a, ref_[key + "cA"], kTol, key + " cA");
            expectNear(d, ref_[key + "cD"], kTol, key + " cD");
            idwt1d(c1, c2, w, b, back);
            expectNear(back, ref_[key + "idwt"], kTol, key + " idwt");
            Dwt2Bands bands;
            dwt2(X, w, b, bands);
            ASSERT_EQ(bands.cA.rows, static_cast<int>(ref_[key + "shape"][0])) << key;
            ASSERT_EQ(bands.cA.cols, static_cast<int>(ref_[key + "shape"][1])) << key;
            expectNear(flat(bands.cA), ref_[key + "A"], kTol, key + " dwt2 cA");
            expectNear(flat(bands.cH), ref_[key + "H"], kTol, key + " dwt2 cH");
            expectNear(flat(bands.cV), ref_[key + "V"], kTol, key + " dwt2 cV");
            expectNear(flat(bands.cD), ref_[key + "D"], kTol, key + " dwt2 cD");
            Dwt2Bands scaled{bands.cA * 0.5, bands.cH, bands.cV * 2.0, bands.cD};
            cv::Mat rec;
            idwt2(scaled, w, b, rec);
            expectNear(flat(rec), ref_[key + "idwt2"], kTol, key + " idwt2");
            // And the plain round trip (PyWavelets returns one extra row/column for odd sizes).
            idwt2(bands, w, b, rec);
            EXPECT_LE(cv::norm(rec(cv::Rect(0, 0, 10, 13)), X, cv::NORM_INF), kTol) << key;
            ++cases;
        }
    EXPECT_EQ(cases, 6);
}

TEST_F(PyWavelets, DwtFusionMatchesTheRuleOnWavedec2) {
    cv::Mat a(37, 29, CV_32F), b(37, 29, CV_32F);
    for (int r = 0; r < 37; ++r)
        for (int c = 0; c < 29; ++c) {
            b.at<float>(r, c) = static_cast<float>(((r * 3 + c * c * 2 + 5 * r * c) % 17) * 0.5 +
                                                   0.1 * std::cos(0.23 * r * c + 0.5 * c));
            a.at<float>(r, c) = static_cast<float>(((r * r + c * 7 + 2 * r * c) % 19) * 0.4 +
                                                   0.1 * std::sin(0.37 * r + 0.11 * c * c));
        }
    for (Wavelet w : {Wavelet::Db1, Wavelet::Db2, Wavelet::Db8}) {
        DwtFusionOptions o;
        o.wavelet = w;
        o.levels = 3;
        DwtFuser fuser(a.size(), o);
        cv::Mat fused;
        ASSERT_EQ(fuser.fuse(a, b, fused), "");
        // Float arithmetic against PyWavelets' double: a few ulps of values up to ~9.
        expectNear(flat(fused), ref_[std::string(waveletName(w)) + "fused"], 2e-5, waveletName(w));
    }
}

// ---- Fusion properties without any reference.
TEST(DwtFusion, FusingAnImageWithItselfGivesItBackAtEveryLevelCountAndOddSize) {
    cv::Mat a(151, 203, CV_32F);
    cv::randu(a, 0.0f, 255.0f);
    for (Wavelet w : {Wavelet::Db1, Wavelet::Db2, Wavelet::Db8})
        for (int levels : {1, 3, 5}) {
            DwtFusionOptions o;
            o.wavelet = w;
            o.levels = levels;
            DwtFuser fuser(a.size(), o);
            cv::Mat fused;
            ASSERT_EQ(fuser.fuse(a, a, fused), "");
            EXPECT_LE(cv::norm(fused, a, cv::NORM_INF), 2e-3) << waveletName(w) << " levels " << levels;
        }
}

TEST(DwtFusion, RefusesWrongTypesAndSizes) {
    DwtFuser fuser(cv::Size(32, 16), DwtFusionOptions{});
    cv::Mat a(16, 32, CV_32F, cv::Scalar(1)), b8(16, 32, CV_8U, cv::Scalar(1)), small(8, 8, CV_32F), out;
    EXPECT_NE(fuser.fuse(a, b8, out), "");
    EXPECT_NE(fuser.fuse(a, small, out), "");
    EXPECT_EQ(fuser.fuse(a, a, out), "");
}

}  // namespace
}  // namespace hotgauge::fusion
