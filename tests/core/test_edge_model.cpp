// Edge model fit: unbiased on blurred, noisy, limb-darkened and saturated bar profiles whose
// ground truth is rendered here by brute-force integration (independent of the model's tables).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "core/measure/bar_profiles.h"
#include "core/measure/edge_model.h"

namespace hotgauge::measure {
namespace {

struct ProfileSpec {
    double e1, e2;       // true silhouette edges (px)
    double level = 0.6;  // bar radiance at the centre (fraction of full scale)
    double limb = 0.3;   // u
    double background = 0.05;
    double glowSlope = 0.0;  // background gradient towards the bar (per px, at the edge)
    double glow = 0.0;       // or the renderer's glow law: glow / (1 + (d / falloff)^2), d from the skin
    double glowFalloffPx = 10.0;
    double sigma = 1.0;
    double noise = 0.0;  // fraction of full scale
    double gain = 1.0;   // exposure; > 1/level saturates
    int length = 0;
};

// Radiance of a cylinder's orthographic cross-section with emission-angle darkening.
double radiance(double x, const ProfileSpec& s) {
    const double c = 0.5 * (s.e1 + s.e2), r = 0.5 * (s.e2 - s.e1);
    const double d = std::max(0.0, std::abs(x - c) - r) / s.glowFalloffPx;
    const double bg =
        s.background + s.glowSlope * std::max(0.0, r * 3 - std::abs(x - c)) + s.glow / (1.0 + d * d);
    if (x <= s.e1 || x >= s.e2) return bg;
    const double cosE = std::sqrt(std::max(0.0, (x - s.e1) * (s.e2 - x))) / r;
    return s.level * (1.0 - s.limb * (1.0 - cosE));
}

// Fine sampling (1/64 px), Gaussian blur by direct convolution, pixel box integration, noise,
// clipping at 1.0, 12-bit quantisation.
std::vector<float> renderProfile(const ProfileSpec& s, std::mt19937& rng) {
    const int sub = 64;
    const int halo = static_cast<int>(std::ceil(6 * s.sigma)) + 2;
    const int n0 = -halo * sub, n1 = (s.length + halo) * sub;
    std::vector<double> fine(n1 - n0);
    for (int i = n0; i < n1; ++i) fine[i - n0] = radiance((i + 0.5) / sub - 0.5, s);
    const int kr = static_cast<int>(std::ceil(5 * s.sigma * sub));
    std::vector<double> k(2 * kr + 1);
    double ks = 0;
    for (int j = -kr; j <= kr; ++j) ks += k[j + kr] = std::exp(-0.5 * std::pow(j / (s.sigma * sub), 2));
    for (double& v : k) v /= ks;
    std::normal_distribution<double> gauss(0.0, 1.0);
    std::vector<float> out(s.length);
    for (int p = 0; p < s.length; ++p) {
        double acc = 0;
        for (int q = 0; q < sub; ++q) {  // pixel p covers [p - 0.5, p + 0.5)
            const int i = p * sub + q - n0;
            double v = 0;
            for (int j = -kr; j <= kr; ++j) v += k[j + kr] * fine[i - j];
            acc += v;
        }
        double v = s.gain * acc / sub + s.noise * gauss(rng);
        v = std::clamp(v, 0.0, 1.0);
        out[p] = static_cast<float>(std::round(v * 4095.0) / 4095.0);
    }
    return out;
}

struct EdgeErrors {
    double mean = 0, rms = 0, maxAbs = 0;
    int failures = 0;
};

// `base` with a bar `width` px wide whose first edge lies `phasePx` (0..1) past pixel 20, and
// 22 px of background beyond the second.
ProfileSpec placed(ProfileSpec base, double width, double phasePx) {
    base.e1 = 20.0 + phasePx;
    base.e2 = base.e1 + width;
    base.length = static_cast<int>(base.e2) + 22;
    return base;
}

// Fits both edges of `trials` profiles with random subpixel placement; returns the errors.
// minInsidePx: the least window inside the bar (the engine's profiles keep 2 px).
EdgeErrors measure(ProfileSpec base, double width, int trials, bool useSigmaGuess = true,
                   int minInsidePx = 0) {
    std::mt19937 rng(1234);
    std::uniform_real_distribution<double> frac(0.0, 1.0);
    EdgeErrors err;
    int count = 0;
    for (int t = 0; t < trials; ++t) {
        const ProfileSpec s = placed(base, width, frac(rng));
        const std::vector<float> prof = renderProfile(s, rng);
        EdgeFitOptions opt;
        opt.sigmaGuessPx = useSigmaGuess ? s.sigma : 1.0;
        opt.clipLevel = 4094.5 / 4095.0;
        opt.barWidthPx = width;
        for (int side : {+1, -1}) {
            const double truth = side > 0 ? s.e1 : s.e2;
            const double guess = truth + (frac(rng) - 0.5) * 2.0;
            // Window: 7 px outside the edge, up to 10 px inside but clear of the far edge's blur.
            const int inside =
                std::max(minInsidePx, static_cast<int>(std::min(10.0, 0.5 * width - 2.0 * s.sigma + 1.0)));
            const int lo = static_cast<int>(std::floor(side > 0 ? guess - 7 : guess - inside));
            const int hi = static_cast<int>(std::ceil(side > 0 ? guess + inside : guess + 7));
            const std::span<const float> win(prof.data() + lo, static_cast<size_t>(hi - lo + 1));
            const EdgeFit f = fitEdge(win, lo, side, guess, opt);
            if (!f.ok) {
                ++err.failures;
                continue;
            }
            const double e = f.edgePx - truth;
            err.mean += e;
            err.rms += e * e;
            err.maxAbs = std::max(err.maxAbs, std::abs(e));
            ++count;
        }
    }
    if (count) {
        err.mean /= count;
        err.rms = std::sqrt(err.rms / count);
    }
    return err;
}

TEST(EdgeModel, ModelMatchesBruteForceRender) {
    std::mt19937 rng(1);
    ProfileSpec s{30.25, 130.25};
    s.length = 160;
    s.limb = 0.0;
    const std::vector<float> prof = renderProfile(s, rng);
    // With no limb darkening the model is a pure blurred step: a = level, k = 0.
    for (int x = 20; x < 45; ++x)
        EXPECT_NEAR(edgeModelValue(x, s.e1, +1, s.sigma, s.background, 0, s.level - s.background, 0, 0),
                    prof[x], 2e-4);
}

TEST(EdgeModel, UnbiasedOnLimbDarkenedBlurredEdges) {
    for (double sigma : {0.7, 1.0, 1.5}) {
        ProfileSpec s{0, 0};
        s.sigma = sigma;
        const EdgeErrors e = measure(s, 80.0, 40);
        EXPECT_EQ(e.failures, 0) << "sigma " << sigma;
        EXPECT_LT(std::abs(e.mean), 0.01) << "sigma " << sigma;
        EXPECT_LT(e.maxAbs, 0.03) << "sigma " << sigma;
    }
}

TEST(EdgeModel, NarrowBarWithStrongLimbDarkening) {
    ProfileSpec s{0, 0};
    s.limb = 0.6;
    s.sigma = 1.2;
    const EdgeErrors e = measure(s, 12.0, 40);
    EXPECT_EQ(e.failures, 0);
    EXPECT_LT(std::abs(e.mean), 0.02);
    EXPECT_LT(e.maxAbs, 0.06);
}

TEST(EdgeModel, NoiseGivesSmallRandomErrorNoBias) {
    ProfileSpec s{0, 0};
    s.noise = 0.01;
    s.glowSlope = 0.001;
    const EdgeErrors e = measure(s, 80.0, 200);
    EXPECT_EQ(e.failures, 0);
    EXPECT_LT(std::abs(e.mean), 0.01);
    // 1 % of full scale on a step of ~0.37 with six free parameters: ~0.1 px per edge and
    // profile (measured 0.11); the measurement averages hundreds of profiles per frame.
    EXPECT_LT(e.rms, 0.15);
}

TEST(EdgeModel, SaturatedBarIsCensoredNotFitted) {
    ProfileSpec s{0, 0};
    s.gain = 1.4;  // the bar's centre would reach 0.84 * 1.4 > 1: clipped plateau
    s.level = 0.84;
    s.noise = 0.003;
    const EdgeErrors e = measure(s, 80.0, 60);
    EXPECT_EQ(e.failures, 0);
    EXPECT_LT(std::abs(e.mean), 0.02);
    EXPECT_LT(e.maxAbs, 0.08);
}

TEST(EdgeModel, HalfHeightThresholdIsBiasedWhereTheModelIsNot) {
    // The reason for the model (docs/physics.md, "Limb darkening"): a half-height crossing is pulled
    // into the bar.
    std::mt19937 rng(3);
    ProfileSpec s{20.25, 100.25};
    s.length = 130;
    s.limb = 0.5;
    const std::vector<float> p = renderProfile(s, rng);
    const double half = 0.5 * (s.background + p[60]);
    int i = 10;
    while (p[i + 1] < half) ++i;
    const double crossing = i + (half - p[i]) / (p[i + 1] - p[i]);
    EXPECT_GT(std::abs(crossing - s.e1), 0.1);
    const std::span<const float> win(p.data() + 13, 18);
    EdgeFitOptions opt;
    opt.barWidthPx = 80;
    const EdgeFit f = fitEdge(win, 13, +1, crossing, opt);
    ASSERT_TRUE(f.ok);
    EXPECT_LT(std::abs(f.edgePx - s.e1), 0.01);
}

// ---- Saturated edges ------------------------------------------------------------------------------

TEST(EdgeModel, ClippedEdgeSigmaAgreesWithItsScatter) {
    // 200 clipped edges (100 noise realisations of a bar at gain 1.5: 40 % of each window
    // censored), the blur held at the truth as the engine holds the shared blur: the reported
    // edgeSigmaPx (the residuals' scatter through the cost's curvature, the clipped samples that
    // hold the model up counted) agrees with the errors' RMS (measured ratio 1.13).
    std::mt19937 rng(99);
    std::uniform_real_distribution<double> frac(0.0, 1.0);
    ProfileSpec base{0, 0};
    base.level = 0.8, base.gain = 1.5, base.noise = 0.01, base.background = 0.12;
    double se = 0, sigma2 = 0;
    int fits = 0, clippedWindows = 0;
    for (int t = 0; t < 100; ++t) {
        const ProfileSpec s = placed(base, 80.0, frac(rng));
        const std::vector<float> prof = renderProfile(s, rng);
        EdgeFitOptions opt;
        opt.sigmaGuessPx = s.sigma;
        opt.fitSigma = false;
        opt.clipLevel = 4094.5 / 4095.0;
        opt.barWidthPx = 80;
        for (int side : {+1, -1}) {
            const double truth = side > 0 ? s.e1 : s.e2, guess = truth + (frac(rng) - 0.5);
            const int lo = static_cast<int>(std::floor(side > 0 ? guess - 7 : guess - 12));
            const int hi = static_cast<int>(std::ceil(side > 0 ? guess + 12 : guess + 7));
            const std::span<const float> win(prof.data() + lo, static_cast<size_t>(hi - lo + 1));
            const EdgeFit f = fitEdge(win, lo, side, guess, opt);
            ASSERT_TRUE(f.ok);
            clippedWindows += f.samplesClipped * 4 >= static_cast<int>(win.size());
            se += (f.edgePx - truth) * (f.edgePx - truth);
            sigma2 += f.edgeSigmaPx * f.edgeSigmaPx;
            ++fits;
        }
    }
    EXPECT_EQ(clippedWindows, fits);
    const double ratio = std::sqrt(se / fits) / std::sqrt(sigma2 / fits);
    std::printf("[ clipped edge ] %d fits: RMS error %.4f px, RMS sigma %.4f px, ratio %.2f\n", fits,
                std::sqrt(se / fits), std::sqrt(sigma2 / fits), ratio);
    EXPECT_GT(ratio, 0.7);
    EXPECT_LT(ratio, 1.4);
}

TEST(EdgeModel, SampleBetweenClippedAndUnclippedPixelsVouchesForItsFloorOnly) {
    // A sample interpolated half and half between two rows of the same edge profile whose noise
    // went opposite ways (+-1 % of full scale, alternating along the profile): where one row
    // clipped and the other did not, the sample is censored, but its blurred radiance is the
    // rows' mean, below the clip. Held to the clip level the model is pushed up there and the
    // edge outwards; held to the floor (the clipped row at the clip level) it is not.
    std::mt19937 rng(5);
    ProfileSpec s{20.3, 100.3};
    s.level = 0.8, s.gain = 1.5, s.background = 0.12, s.length = 122;
    const std::vector<float> clean = renderProfile(s, rng);
    const float clip = 0.995f;
    std::vector<float> samples(clean.size()), floors(clean.size());
    int mixed = 0;
    for (size_t i = 0; i < clean.size(); ++i) {
        const float d = i % 2 ? 0.01f : -0.01f;
        const float a = std::min(1.0f, clean[i] + d), b = std::min(1.0f, clean[i] - d);
        const bool censored = std::max(a, b) >= clip;
        mixed += censored && std::min(a, b) < clip;
        samples[i] = censored ? std::max(a, b) : 0.5f * (a + b);
        floors[i] = 0.5f * (std::min(a, clip) + std::min(b, clip));
    }
    EdgeFitOptions opt;
    opt.fitSigma = false;
    opt.clipLevel = clip;
    opt.barWidthPx = 80;
    double errClip = 0, errFloor = 0;
    for (int side : {+1, -1}) {
        const double truth = side > 0 ? s.e1 : s.e2;
        const int lo = static_cast<int>(side > 0 ? truth - 7 : truth - 12), n = 20;
        const std::span<const float> win(samples.data() + lo, n), fl(floors.data() + lo, n);
        const EdgeFit atClip = fitEdge(win, lo, side, truth, opt),
                      atFloor = fitEdge(win, lo, side, truth, opt, fl);
        ASSERT_TRUE(atClip.ok && atFloor.ok);
        errClip = std::max(errClip, (atClip.edgePx - truth) * -side);  // outwards
        errFloor = std::max(errFloor, std::abs(atFloor.edgePx - truth));
    }
    std::printf(
        "[ clipped edge ] %d mixed samples: outwards %.4f px at the clip level, |error| %.4f px at the "
        "floor\n",
        mixed, errClip, errFloor);
    EXPECT_GE(mixed, 2);
    EXPECT_LT(errFloor, 0.01);
    EXPECT_GT(errClip, 2 * errFloor);
}

TEST(EdgeModel, BarClippedInPartTakesTheBlurOfItsUnclippedEdges) {
    // A vertical bar whose upper half clips (gain 1.5: 40 % of each edge window) and lower half
    // does not (gain 1.0), lens blur 1.0 px but configured as 1.3. The unclipped edges fit their
    // own blur; the clipped ones cannot and hold one: the configured 1.3 pulled them 0.17 px
    // inwards each; the median of the unclipped edges' fits (bar_profiles.cpp) does not.
    std::mt19937 rng(11);
    ProfileSpec s{50.3, 110.3};
    s.level = 0.8, s.background = 0.12, s.length = 160;
    ProfileSpec hot = s;
    hot.gain = 1.5;
    const std::vector<float> cool = renderProfile(s, rng), clipped = renderProfile(hot, rng);
    cv::Mat img(480, s.length, CV_32F);
    std::normal_distribution<float> noise(0.0f, 0.004f);
    for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x)
            img.at<float>(y, x) = std::clamp((y < img.rows / 2 ? clipped : cool)[x] + noise(rng), 0.0f, 1.0f);
    ProfileOptions po;
    po.sigmaGuessPx = 1.3;
    const BarObservation obs = observeBar(img, po);
    ASSERT_TRUE(obs.found) << obs.why;
    double out[2] = {0, 0};  // mean outwards error: clipped half, unclipped half
    int n[2] = {0, 0};
    for (const BarProfile& p : obs.profiles) {
        if (!p.ok || std::abs(p.edge[0].px.y - img.rows / 2) < 3) continue;
        const int half = p.edge[0].px.y < img.rows / 2 ? 0 : 1;
        for (const EdgePoint& e : p.edge) {
            out[half] += std::abs(e.px.x - s.e1) < std::abs(e.px.x - s.e2) ? s.e1 - e.px.x : e.px.x - s.e2;
            ++n[half];
        }
    }
    ASSERT_GT(n[0], 20);
    ASSERT_GT(n[1], 20);
    for (int h = 0; h < 2; ++h) out[h] /= n[h];
    std::printf(
        "[ clipped edge ] blur configured 1.3 for 1.0: clipped edges %+.4f px, unclipped %+.4f px outwards\n",
        out[0], out[1]);
    EXPECT_LT(std::abs(out[0]), 0.02);
    EXPECT_LT(std::abs(out[1]), 0.02);
}

// ---- Thin bars: both edges in one model (fitBarProfile) ---------------------------------------------

struct BarErrors {
    double mean[2] = {0, 0};  // signed, per edge (positive = outwards)
    double rms = 0, maxAbs = 0, widthMean = 0;
    int failures = 0, fits = 0;
};

// Fits `trials` thin profiles of `width` px at random subpixel placement, both edges at once,
// from starting guesses off by up to +-1 px; errors against the rendered truth.
BarErrors measureBar(ProfileSpec base, double width, int trials, bool fitSigma = true) {
    std::mt19937 rng(4321);
    std::uniform_real_distribution<double> frac(0.0, 1.0);
    BarErrors err;
    for (int t = 0; t < trials; ++t) {
        const ProfileSpec s = placed(base, width, frac(rng));
        const std::vector<float> prof = renderProfile(s, rng);
        EdgeFitOptions opt;
        opt.sigmaGuessPx = fitSigma ? 1.0 : s.sigma;
        opt.fitSigma = fitSigma;
        opt.clipLevel = 4094.5 / 4095.0;
        const double g0 = s.e1 + (frac(rng) - 0.5) * 2.0, g1 = s.e2 + (frac(rng) - 0.5) * 2.0;
        const int lo = static_cast<int>(std::floor(g0 - 7)), hi = static_cast<int>(std::ceil(g1 + 7));
        const std::span<const float> win(prof.data() + lo, static_cast<size_t>(hi - lo + 1));
        const BarFit f = fitBarProfile(win, lo, g0, g1, opt);
        if (!f.ok) {
            ++err.failures;
            continue;
        }
        const double e[2] = {s.e1 - f.edgePx[0], f.edgePx[1] - s.e2};
        for (int k = 0; k < 2; ++k) {
            err.mean[k] += e[k];
            err.rms += e[k] * e[k];
            err.maxAbs = std::max(err.maxAbs, std::abs(e[k]));
        }
        err.widthMean += e[0] + e[1];
        ++err.fits;
    }
    if (err.fits) {
        for (double& m : err.mean) m /= err.fits;
        err.rms = std::sqrt(err.rms / (2 * err.fits));
        err.widthMean /= err.fits;
    }
    return err;
}

TEST(BarModel, MatchesBruteForceRender) {
    std::mt19937 rng(7);
    // The model serves bars below ~10 px (32 quadrature nodes: exact to the render's own error up
    // to a half width of ~9 sigma).
    for (double width : {3.0, 5.7, 8.0, 12.0}) {
        for (double sigma : {0.7, 1.5}) {
            ProfileSpec s{20.3, 20.3 + width};
            s.sigma = sigma;
            s.limb = 0.5;
            s.length = static_cast<int>(s.e2) + 20;
            const std::vector<float> prof = renderProfile(s, rng);
            // Emission law level (1 - u + u cos): step a = level (1 - u) - background, limb k = level u.
            const double a = s.level * (1 - s.limb) - s.background, k = s.level * s.limb;
            double worst = 0;
            for (int x = 10; x < s.length - 5; ++x)
                worst = std::max(
                    worst, std::abs(barModelValue(x, s.e1, s.e2, sigma, s.background, 0, a, k) - prof[x]));
            // 12-bit quantisation 1.2e-4; the brute-force render itself is off by ~4e-4 at sigma 0.7
            // (a 64-node quadrature gives the same figure).
            EXPECT_LT(worst, 5e-4) << "width " << width << " sigma " << sigma;
        }
    }
}

TEST(BarModel, ThinBarsUnbiasedWhereSeparateEdgeFitsAreNot) {
    // Blur known (the engine shares one blur over a bar's profiles, bar_profiles.cpp), guesses
    // off by up to +-1 px, 12-bit samples, no noise.
    for (double width : {4.0, 5.7, 8.0, 10.0}) {
        for (double sigma : {0.7, 1.0, 1.5}) {
            for (double limb : {0.3, 0.6}) {
                ProfileSpec s{0, 0};
                s.sigma = sigma;
                s.limb = limb;
                const BarErrors e = measureBar(s, width, 40, /*fitSigma=*/false);
                const std::string what = "width " + std::to_string(width) + " sigma " +
                                         std::to_string(sigma) + " limb " + std::to_string(limb);
                EXPECT_EQ(e.failures, 0) << what;
                EXPECT_LT(std::abs(e.mean[0]), 0.02) << what;
                EXPECT_LT(std::abs(e.mean[1]), 0.02) << what;
                EXPECT_LT(e.maxAbs, 0.06) << what;
            }
        }
    }
    // What the joint model replaces: at 5.7 px two separate windows (2 px inside each edge, the
    // most that leaves the other edge's blur out) give edges off by a sizeable fraction of a pixel.
    ProfileSpec s{0, 0};
    const EdgeErrors sep = measure(s, 5.7, 40, true, 2);
    EXPECT_GT(sep.maxAbs, 0.1);
}

TEST(BarModel, ThinBarFitsItsOwnBlurWhereItCan) {
    // With the blur free a single profile is unbiased as long as the bar is wide against it
    // (noise-free); narrower, width and blur trade off, which is why the engine shares the blur.
    for (double width : {5.7, 8.0}) {
        for (double sigma : {0.7, 1.0}) {
            ProfileSpec s{0, 0};
            s.sigma = sigma;
            const BarErrors e = measureBar(s, width, 40);
            EXPECT_EQ(e.failures, 0);
            EXPECT_LT(std::abs(e.mean[0]), 0.01) << width << " " << sigma;
            EXPECT_LT(std::abs(e.mean[1]), 0.01) << width << " " << sigma;
        }
    }
}

TEST(BarModel, NoisyThinBarHasNoBias) {
    // 1 % of full scale noise (a 0.6 bar), the floor's glow (a third of the background again,
    // halved 10 px from the skin, the renderer's law), blur known, 400 profiles each.
    for (double width : {5.0, 5.7, 8.0}) {
        for (double limb : {0.3, 0.6}) {
            ProfileSpec s{0, 0};
            s.noise = 0.01;
            s.glow = 0.02;
            s.limb = limb;
            const BarErrors e = measureBar(s, width, 400, /*fitSigma=*/false);
            EXPECT_LE(e.failures, 4) << "width " << width;
            // Per profile ~0.15-0.2 px (eight parameters on ~20 samples); the mean over 400
            // profiles has a standard error of ~0.01 px. What is left grows as the bar narrows
            // (0.055 px at 5 px, measured): the engine refuses bars under 5 px
            // (MeasureOptions::minBarWidthPx).
            std::printf("[ thin bar ] width %.1f px, limb %.1f: mean error %+.4f / %+.4f px, rms %.3f px\n",
                        width, limb, e.mean[0], e.mean[1], e.rms);
            EXPECT_LT(std::abs(e.mean[0]), 0.06) << "width " << width << " limb " << limb;
            EXPECT_LT(std::abs(e.mean[1]), 0.06) << "width " << width << " limb " << limb;
            EXPECT_LT(e.rms, 0.3) << "width " << width;
        }
    }
}

TEST(BarModel, SaturatedThinBarWithKnownBlur) {
    ProfileSpec s{0, 0};
    s.gain = 1.4;
    s.level = 0.84;
    s.noise = 0.003;
    const BarErrors e = measureBar(s, 8.0, 60, /*fitSigma=*/false);
    EXPECT_EQ(e.failures, 0);
    EXPECT_LT(std::abs(e.mean[0]), 0.03);
    EXPECT_LT(std::abs(e.mean[1]), 0.03);
}

TEST(EdgeModel, FlatProfileIsRejected) {
    std::vector<float> flat(20, 0.3f);
    const EdgeFit f = fitEdge(flat, 0, +1, 10, {});
    EXPECT_FALSE(f.ok && f.stepLevel > 0.01);
}

}  // namespace
}  // namespace hotgauge::measure
