// A recording (docs/formats.md) replayed as the two cameras: at its recorded pace, stamped on
// this host's clock as live cameras would be, or as fast as the pipeline takes the frames, in the
// recording's timestamp order (so every pair is measured, as `hotgauge measure` does), optionally
// looping.
#pragma once

#include <memory>
#include <string>

#include "io/frame_source.h"

namespace hotgauge::io {

struct ReplayOptions {
    std::string dir;
    bool loop = false;
    bool maxPace = false;  // false: at the recorded pace (a live source); true: as fast as taken
    bool preload = false;  // decode every frame into memory at open (benchmarks: no decoding counted)
};

class ReplayRecording;

// Opens the recording (timestamps and the first frame of each camera, for the format) and makes
// the two sources, which share the replay's clock. Returns "" or an error naming the folder.
[[nodiscard]] std::string openReplay(const ReplayOptions& options, FrameSourcePtr& left,
                                     FrameSourcePtr& right);

}  // namespace hotgauge::io
