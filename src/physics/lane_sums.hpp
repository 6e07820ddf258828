// Sums in fixed lanes: term c of a sequence is added to partial sum c mod kLanes, and the
// partials are combined in a fixed order at the end. The loop over one block of kLanes terms
// vectorises (as one 8-wide, two 4-wide or four 2-wide operations: the compiler's choice), but
// which terms meet in which partial is fixed by the source, so the result depends on the
// sequence of terms alone: not on the vector width, the alignment of the arrays, the thread, or
// the machine. Sequences are padded to whole blocks with terms that are exact zeros.
#pragma once

#include <cstddef>

namespace sphark {

inline constexpr int kLanes = 8;

// n rounded up to a whole number of lane blocks.
inline constexpr size_t LanePadded(size_t n) { return (n + kLanes - 1) / kLanes * kLanes; }

// The partials' total, in a fixed pairwise order.
inline double LaneTotal(const double (&p)[kLanes]) {
  return ((p[0] + p[1]) + (p[2] + p[3])) + ((p[4] + p[5]) + (p[6] + p[7]));
}

}  // namespace sphark
