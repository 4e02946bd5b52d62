// `hotgauge metrics`: the paper's no-reference fusion metrics of a fused image.
#include <cstdio>
#include <opencv2/core.hpp>

#include "common/args.h"
#include "core/image_util.h"
#include "io/recording.h"
#include "study/metrics.h"
#include "tools/commands.h"

namespace hotgauge::tools {

int runMetrics(const std::vector<std::string>& args) {
    std::string a, b, f, feature = "pixels";
    bool json = false;
    ArgParser ap(
        "metrics", "metrics A B FUSED [--json] [--fmi-feature pixels|gradient]",
        "Prints EN, SD, SF, AG, MI, FMI and SCD of FUSED against the sources A and B (8-bit grey;\n"
        "colour is converted to grey, 16-bit scaled to 8 bits). Definitions: docs/fusion.md.",
        "exit codes: 0 ok, 64 bad command line, 65 an image that cannot be decoded or images that do not\n"
        "match, 66 an image that is not there (the table: 'hotgauge --help')");
    ap.positional("A", &a, "first source image");
    ap.positional("B", &b, "second source image");
    ap.positional("FUSED", &f, "fused image");
    ap.flag("--json", &json, "one JSON object with keys EN, SD, SF, AG, MI, FMI, SCD");
    ap.text("--fmi-feature", "NAME", &feature, "FMI feature: pixels (default) or gradient");
    if (const int rc = ap.parse(args); rc >= 0) return rc;
    if (feature != "pixels" && feature != "gradient")
        return ap.fail(kExitUsage, "--fmi-feature must be pixels or gradient, not '" + feature + "'");
    cv::Mat img[3];
    const std::string paths[3] = {a, b, f};
    for (int k = 0; k < 3; ++k) {
        cv::Mat raw, grey;
        if (const std::string err = io::readImage(paths[k], raw); !err.empty())
            return ap.fail({unusableInputKind(paths[k]), err});
        toGrey(raw, grey);
        if (grey.depth() == CV_16U)
            grey.convertTo(img[k], CV_8U, 1.0 / 257.0);
        else if (grey.depth() == CV_8U)
            img[k] = grey;
        else
            return ap.fail(kExitDataErr, paths[k] + ": 8- or 16-bit images only");
    }
    fusion::FusionMetrics m;
    if (const std::string err = fusion::fusionMetrics(
            img[0], img[1], img[2], m,
            feature == "gradient" ? fusion::FmiFeature::Gradient : fusion::FmiFeature::Pixels);
        !err.empty())
        return ap.fail(kExitDataErr, err);
    if (json) {
        std::printf(
            "{\"EN\": %.17g, \"SD\": %.17g, \"SF\": %.17g, \"AG\": %.17g, \"MI\": %.17g, \"FMI\": %.17g, "
            "\"SCD\": %.17g}\n",
            m.en, m.sd, m.sf, m.ag, m.mi, m.fmi, m.scd);
    } else {
        std::printf("EN  %.6f\nSD  %.6f\nSF  %.6f\nAG  %.6f\nMI  %.6f\nFMI %.6f  (%s)\nSCD %.6f\n", m.en,
                    m.sd, m.sf, m.ag, m.mi, m.fmi, feature.c_str(), m.scd);
    }
    return kExitOk;
}

}  // namespace hotgauge::tools
