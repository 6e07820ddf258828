// KthSmallest: the k-th smallest of n doubles (Hoare's quickselect, with each partition a
// branch-free compaction instead of std::nth_element's exchanges). The h solve's k-NN guess
// takes the 58th of ~125 list distances once per chunk of 32 particles; on such data
// nth_element's compares are unpredictable branches (1.4% of the 3-D Sod benchmark's samples in
// perf). A selection returns one of its inputs, exactly, so the result is the same bits as
// nth_element's (tests/test_kth_smallest.cpp checks it against std::nth_element).
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#include "util/target_clones.hpp"

namespace sphark {

// The k-th smallest (1 <= k <= n) of v[0..n), NaN-free (and, for the same bits as any other
// selection, without both -0 and +0). buf: scratch, grown to 3 n.
SPHARK_INLINE double KthSmallest(const double *v, size_t n, size_t k, std::vector<double> &buf) {
  if (buf.size() < 3 * n) buf.resize(3 * n);
  double *src = buf.data(), *lo = src + n, *hi = lo + n;
  std::copy(v, v + n, src);
  for (;;) {
    // Pivot: the median of the first, middle and last.
    const double x0 = src[0], x1 = src[n / 2], x2 = src[n - 1];
    const double p = std::max(std::min(x0, x1), std::min(std::max(x0, x1), x2));
    // Three ways, branch-free: below p into lo, above p into hi, equal to p counted.
    size_t nl = 0, nh = 0;
    for (size_t c = 0; c < n; ++c) {
      const double x = src[c];
      lo[nl] = x;
      nl += x < p;
      hi[nh] = x;
      nh += x > p;
    }
    if (k <= nl) {  // among those below p: they become the source
      n = nl;
      std::swap(src, lo);
    } else if (k <= n - nh) {  // p itself (it is one of the inputs: n - nh - nl >= 1)
      return p;
    } else {  // among those above p
      k -= n - nh;
      n = nh;
      std::swap(src, hi);
    }
  }
}

}  // namespace sphark
