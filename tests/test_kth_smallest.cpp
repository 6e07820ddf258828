// KthSmallest (src/util/kth_smallest.hpp) against std::nth_element, the same value bit for bit:
// random lists of the h solve's sizes, lists with many equal values, sorted and reversed ones,
// every k of each; and the single element.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <random>
#include <vector>

#include "util/kth_smallest.hpp"

namespace {

double Reference(std::vector<double> v, size_t k) {
  std::nth_element(v.begin(), v.begin() + (k - 1), v.end());
  return v[k - 1];
}

// Every k of v: KthSmallest equals nth_element's k-th bit for bit, and leaves v unchanged.
void ExpectEveryK(const std::vector<double> &v, std::vector<double> &buf) {
  const std::vector<double> copy = v;
  for (size_t k = 1; k <= v.size(); ++k) {
    const double got = sphark::KthSmallest(v.data(), v.size(), k, buf);
    ASSERT_EQ(std::bit_cast<std::uint64_t>(got), std::bit_cast<std::uint64_t>(Reference(v, k)))
        << "n " << v.size() << ", k " << k;
  }
  EXPECT_EQ(v, copy);
}

TEST(KthSmallest, EqualsNthElement) {
  std::mt19937_64 rng(1222);
  std::uniform_real_distribution<double> u(0.0, 1.3);
  std::uniform_int_distribution<int> few(0, 5);
  std::vector<double> buf;
  for (int trial = 0; trial < 300; ++trial) {
    const size_t n = 1 + trial % 257;
    std::vector<double> v(n);
    for (double &x : v) x = u(rng);
    if (trial % 3 == 0) v[0] = 0.0;  // the particle itself, at distance 0
    ExpectEveryK(v, buf);
    for (double &x : v) x = 0.25 * few(rng);  // many ties
    ExpectEveryK(v, buf);
    std::sort(v.begin(), v.end());
    ExpectEveryK(v, buf);
    std::reverse(v.begin(), v.end());
    ExpectEveryK(v, buf);
  }
}

TEST(KthSmallest, AllEqualAndSingle) {
  std::vector<double> buf;
  ExpectEveryK(std::vector<double>(100, 0.5), buf);
  ExpectEveryK({3.0}, buf);
  ExpectEveryK({0.0, 0.0, 1.0}, buf);
  // (-0 and +0 compare equal, so either may be returned for one another: distances are never
  // -0, sqrt(+0) being +0.)
}

}  // namespace
