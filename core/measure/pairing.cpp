// Streaming nearest-timestamp pairing with one frame of look-ahead per camera.
#include "core/measure/pairing.h"

#include <algorithm>
#include <cstdlib>

namespace hotgauge::measure {

std::optional<FramePair> Pairer::next(bool flush) {
    // A camera that delivers nothing more has no look-ahead to wait for.
    const bool done[2] = {flush || ended_[0], flush || ended_[1]};
    while (!left_.empty() && !right_.empty()) {
        const StampRef& l = left_.front();
        const StampRef& r = right_.front();
        const std::int64_t d = std::llabs(r.monoNs - l.monoNs);
        if (r.monoNs < l.monoNs - toleranceNs_) {
            drop(1);
            continue;
        }
        if (l.monoNs < r.monoNs - toleranceNs_) {
            drop(0);
            continue;
        }
        // Within tolerance. A later right frame can only be nearer to l if r is before l, and a
        // later left frame can only be nearer to r if l is before r: look one frame ahead.
        // A later frame comes at least minIntervalNs_ after: it cannot be nearer when that
        // exceeds twice the distance.
        const bool certain = minIntervalNs_ > 2 * d;
        if (r.monoNs < l.monoNs) {
            if (right_.size() < 2 && !done[1] && !certain) return std::nullopt;
            if (right_.size() >= 2 && std::llabs(right_[1].monoNs - l.monoNs) < d) {
                drop(1);
                continue;
            }
        } else if (l.monoNs < r.monoNs) {
            if (left_.size() < 2 && !done[0] && !certain) return std::nullopt;
            if (left_.size() >= 2 && std::llabs(left_[1].monoNs - r.monoNs) < d) {
                drop(0);
                continue;
            }
        }
        FramePair p{l, r};
        left_.pop_front();
        right_.pop_front();
        return p;
    }
    if (flush || (right_.empty() && ended_[1]))
        while (!left_.empty()) drop(0);
    if (flush || (left_.empty() && ended_[0]))
        while (!right_.empty()) drop(1);
    return std::nullopt;
}

void Pairer::drop(int side) {
    StampQueue& q = side == 0 ? left_ : right_;
    const StampRef s = q.front();
    q.pop_front();
    ++unpaired_[side];
    if (onUnpaired_) onUnpaired_(side, s);
}

void Pairer::expire(std::int64_t maxWaitNs) {
    for (int side = 0; side < 2; ++side) {
        StampQueue& q = side == 0 ? left_ : right_;
        while (q.size() > 1 && q.front().monoNs < q.back().monoNs - maxWaitNs) drop(side);
    }
}

std::vector<FramePair> pairAll(const std::vector<StampRef>& left, const std::vector<StampRef>& right,
                               std::int64_t toleranceNs, std::int64_t* unpairedLeft,
                               std::int64_t* unpairedRight) {
    Pairer p(toleranceNs);
    std::vector<FramePair> out;
    // Feed in time order, as cameras would deliver, so the streaming logic is what runs.
    size_t i = 0, j = 0;
    while (i < left.size() || j < right.size()) {
        if (j >= right.size() || (i < left.size() && left[i].monoNs <= right[j].monoNs)) {
            p.pushLeft(left[i++]);
        } else {
            p.pushRight(right[j++]);
        }
        while (auto fp = p.next()) out.push_back(*fp);
    }
    while (auto fp = p.next(true)) out.push_back(*fp);
    if (unpairedLeft) *unpairedLeft = p.unpairedLeft();
    if (unpairedRight) *unpairedRight = p.unpairedRight();
    return out;
}

std::int64_t halfMedianIntervalNs(const std::vector<StampRef>& stamps) {
    if (stamps.size() < 2) return 0;
    std::vector<std::int64_t> d;
    for (size_t i = 1; i < stamps.size(); ++i) d.push_back(stamps[i].monoNs - stamps[i - 1].monoNs);
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
    return d[d.size() / 2] / 2;
}

}  // namespace hotgauge::measure
