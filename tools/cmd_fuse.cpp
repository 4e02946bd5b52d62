// `hotgauge fuse`: fuse two already registered images with FFT or DWT fusion.
#include <cstdio>
#include <opencv2/core.hpp>

#include "common/args.h"
#include "core/image_util.h"
#include "io/recording.h"
#include "study/fusion_method.h"
#include "tools/commands.h"
#include "tools/fft_wisdom.h"

namespace hotgauge::tools {

int runFuse(const std::vector<std::string>& args) {
    std::string method = "fft", left, right, out, wisdom;
    std::int64_t levels = 3, threads = 2;
    ArgParser ap(
        "fuse", "fuse --method fft|dwt2|dwt4|dwt16 LEFT RIGHT --out FUSED.png [options]",
        "Fuses two registered grey images of the same size. fft: per frequency the larger-magnitude\n"
        "coefficient of the mirrored images (FFTW, the method the measurement uses); dwt2/dwt4/dwt16:\n"
        "Daubechies db1/db2/db8, approximation averaged, larger-magnitude detail kept. The output has\n"
        "the inputs' bit depth (colour inputs are converted to grey).",
        "exit codes: 0 ok, 64 bad command line, 65 images unreadable or of different sizes,\n"
        "66 missing input, 73 cannot write the output");
    ap.text("--method", "NAME", &method, "fft (default), dwt2, dwt4 or dwt16");
    ap.positional("LEFT", &left, "first image (the reference view)");
    ap.positional("RIGHT", &right, "second image, already registered onto LEFT");
    ap.text("--out", "FUSED.png", &out, "output image", true);
    ap.integer("--levels", "N", &levels, "DWT decomposition levels (default 3)", 1, 10);
    ap.integer("--threads", "N", &threads, "FFTW threads (default 2)", 1, 64);
    ap.text("--wisdom", "FILE", &wisdom, "FFTW wisdom file (default ~/.cache/hotgauge/fftw-wisdom)");
    if (const int rc = ap.parse(args); rc >= 0) return rc;
    const auto m = fusion::parseMethod(method);
    if (!m) return ap.fail(kExitUsage, "unknown --method '" + method + "' (fft, dwt2, dwt4, dwt16)");

    cv::Mat img[2];
    const std::string paths[2] = {left, right};
    for (int k = 0; k < 2; ++k) {
        cv::Mat raw;
        if (const std::string err = io::readImage(paths[k], raw); !err.empty())
            return ap.fail({unusableInputKind(paths[k]), err});
        toGrey(raw, img[k]);
    }
    if (img[0].size() != img[1].size())
        return ap.fail(kExitDataErr,
                       left + " and " + right + " differ in size (register RIGHT onto LEFT first)");
    if (img[0].depth() != img[1].depth()) return ap.fail(kExitDataErr, "the images differ in bit depth");
    const int depth = img[0].depth();
    if (depth != CV_8U && depth != CV_16U) return ap.fail(kExitDataErr, "8- or 16-bit images only");
    cv::Mat fa, fb, fused, result;
    img[0].convertTo(fa, CV_32F);
    img[1].convertTo(fb, CV_32F);
    const std::string wp = wisdomPath(wisdom);
    if (*m == fusion::FusionMethod::Fft) loadWisdom(wp);
    fusion::FuserOptions o;
    o.fft.threads = static_cast<int>(threads);
    o.dwtLevels = static_cast<int>(levels);
    fusion::Fuser fuser(*m, fa.size(), o);
    if (*m == fusion::FusionMethod::Fft) saveWisdom(wp);
    if (const std::string err = fuser.fuse(fa, fb, fused); !err.empty()) return ap.fail(kExitDataErr, err);
    fused.convertTo(result, depth);  // rounded, saturated
    if (const std::string err = io::writeImage(out, result); !err.empty())
        return ap.fail(kExitCantCreat, err);
    std::printf("wrote %s (%s, %dx%d)\n", out.c_str(), fusion::methodLabel(*m), result.cols, result.rows);
    return kExitOk;
}

}  // namespace hotgauge::tools
