// tests/test_neighbours.cpp — the k-d tree against brute force (exact equality of index sets and
// of r2 values), over 1/2/3-D open, periodic, offset/unequal and mixed boxes; ties on lattices;
// coincident particles; thread-count independence; error codes and messages.
#include <gtest/gtest.h>
#include <omp.h>
#include <petscsys.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "sphark/neighbours.hpp"

namespace {

using sphark::Box;
using sphark::KdTree;
using sphark::NeighbourList;

// --- Brute force: O(N^2), Box::distance2 on wrapped coordinates, (r2, index) ordering ---------
using Pair = std::pair<double, PetscInt>;  // (r2, index): std::pair's < is the required order

std::vector<double> Wrapped(const std::vector<double> &x, const Box &box) {
  std::vector<double> w(x);
  for (size_t p = 0; p < w.size(); ++p) w[p] = box.wrap((int)(p % box.dim), w[p]);
  return w;
}

// k nearest of every particle: itself first, then the k-1 best others by (r2, index).
void BruteKNearestAll(const std::vector<double> &x, const Box &box, PetscInt k,
                      std::vector<PetscInt> *index, std::vector<double> *r2) {
  const std::vector<double> w = Wrapped(x, box);
  const PetscInt n = (PetscInt)(w.size() / box.dim);
  index->assign((size_t)n * k, -1);
  r2->assign((size_t)n * k, -1);
  std::vector<Pair> all;
  for (PetscInt i = 0; i < n; ++i) {
    all.clear();
    for (PetscInt j = 0; j < n; ++j)
      if (j != i) all.emplace_back(box.distance2(&w[(size_t)i * box.dim], &w[(size_t)j * box.dim]), j);
    std::partial_sort(all.begin(), all.begin() + (k - 1), all.end());
    (*index)[(size_t)i * k] = i;
    (*r2)[(size_t)i * k] = box.distance2(&w[(size_t)i * box.dim], &w[(size_t)i * box.dim]);
    for (PetscInt a = 1; a < k; ++a) {
      (*index)[(size_t)i * k + a] = all[a - 1].second;
      (*r2)[(size_t)i * k + a] = all[a - 1].first;
    }
  }
}

// k nearest of a point q (not wrapped by the caller).
std::vector<Pair> BruteKNearest(const std::vector<double> &x, const Box &box, const double *q, PetscInt k) {
  const std::vector<double> w = Wrapped(x, box);
  double qw[3];
  for (int a = 0; a < box.dim; ++a) qw[a] = box.wrap(a, q[a]);
  std::vector<Pair> all;
  for (size_t j = 0; j < w.size() / box.dim; ++j)
    all.emplace_back(box.distance2(qw, &w[j * box.dim]), (PetscInt)j);
  std::partial_sort(all.begin(), all.begin() + k, all.end());
  all.resize(k);
  return all;
}

// All j with distance2(q, x_j) < radius^2, sorted by (r2, index).
std::vector<Pair> BruteWithin(const std::vector<double> &w, const Box &box, const double *qw, double radius) {
  std::vector<Pair> out;
  for (size_t j = 0; j < w.size() / box.dim; ++j) {
    const double d2 = box.distance2(qw, &w[j * box.dim]);
    if (d2 < radius * radius) out.emplace_back(d2, (PetscInt)j);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// WithinAll by brute force: self moved to the front of its (sorted) row.
NeighbourList BruteWithinAll(const std::vector<double> &x, const Box &box, const std::vector<double> &radius) {
  const std::vector<double> w = Wrapped(x, box);
  const PetscInt n = (PetscInt)radius.size();
  NeighbourList list;
  list.offset.push_back(0);
  for (PetscInt i = 0; i < n; ++i) {
    std::vector<Pair> row = BruteWithin(w, box, &w[(size_t)i * box.dim], radius[i]);
    auto self = std::find_if(row.begin(), row.end(), [i](const Pair &p) { return p.second == i; });
    if (self != row.end()) std::rotate(row.begin(), self, self + 1);
    for (const Pair &p : row) {
      list.r2.push_back(p.first);
      list.index.push_back(p.second);
    }
    list.offset.push_back((PetscInt)list.index.size());
  }
  return list;
}

// --- Boxes and points --------------------------------------------------------------------------
struct Case {
  const char *name;
  int dim;
  double lo[3], len[3];
  bool periodic[3];
};

Box MakeBox(const Case &c) {
  Box b;
  b.dim = c.dim;
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = c.lo[a];
    b.len[a] = c.len[a];
    b.periodic[a] = c.periodic[a];
  }
  return b;
}

// n uniform points in the box; on periodic axes a tenth lie up to one length outside it (the
// tree wraps them, brute force wraps them the same way).
std::vector<double> RandomPoints(const Box &box, PetscInt n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> x((size_t)n * box.dim);
  for (PetscInt i = 0; i < n; ++i)
    for (int a = 0; a < box.dim; ++a) {
      double s = u(rng);
      if (box.periodic[a] && i % 10 == 3) s = 3.0 * s - 1.0;
      x[(size_t)i * box.dim + a] = box.lo[a] + s * box.len[a];
    }
  return x;
}

// Radius whose ball holds about `count` particles on average.
double RadiusFor(const Box &box, PetscInt n, double count) {
  double vol = 1;
  for (int a = 0; a < box.dim; ++a) vol *= box.len[a];
  const double ball = count * vol / n;
  const double unit = box.dim == 1 ? 2.0 : box.dim == 2 ? std::numbers::pi : 4.0 * std::numbers::pi / 3.0;
  return std::pow(ball / unit, 1.0 / box.dim);
}

const Case kCases[] = {
    {"open1", 1, {0, 0, 0}, {1, 1, 1}, {false, false, false}},
    {"periodic1", 1, {0, 0, 0}, {1, 1, 1}, {true, false, false}},
    {"open2", 2, {0, 0, 0}, {1, 1, 1}, {false, false, false}},
    {"periodic2", 2, {0, 0, 0}, {1, 1, 1}, {true, true, false}},
    {"open3", 3, {0, 0, 0}, {1, 1, 1}, {false, false, false}},
    {"periodic3", 3, {0, 0, 0}, {1, 1, 1}, {true, true, true}},
    {"periodic3_offset_unequal", 3, {-1.5, 2.0, 0.25}, {3.0, 1.0, 2.0}, {true, true, true}},
    {"open3_offset_unequal", 3, {-1.5, 2.0, 0.25}, {3.0, 1.0, 2.0}, {false, false, false}},
    {"mixed3", 3, {-0.5, 1.0, 0.0}, {2.0, 1.0, 0.5}, {true, false, true}},
    {"mixed2", 2, {10.0, -3.0, 0.0}, {1.0, 4.0, 1.0}, {false, true, false}},
};

constexpr PetscInt kN = 2500;

class NeighbourCase : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    box_ = MakeBox(GetParam());
    x_ = RandomPoints(box_, kN, 1234u + (unsigned)GetParam().dim * 17u + (unsigned)GetParam().periodic[0]);
    ASSERT_EQ(tree_.Build(x_.data(), kN, box_.dim, box_), 0);
    ASSERT_EQ(tree_.size(), kN);
  }
  Box box_;
  std::vector<double> x_;
  KdTree tree_;
};

void ExpectKNearestAllMatches(const KdTree &tree, const std::vector<double> &x, const Box &box, PetscInt k) {
  const PetscInt n = tree.size();
  std::vector<PetscInt> index((size_t)n * k, -7), bindex;
  std::vector<double> r2((size_t)n * k, -7.0), br2;
  ASSERT_EQ(tree.KNearestAll(k, index.data(), r2.data()), 0);
  BruteKNearestAll(x, box, k, &bindex, &br2);
  PetscInt mismatches = 0;
  for (size_t p = 0; p < index.size(); ++p)
    if (index[p] != bindex[p] || r2[p] != br2[p]) ++mismatches;
  EXPECT_EQ(mismatches, 0) << "k = " << k;
  for (size_t p = 0; p < index.size() && mismatches; ++p)
    if (index[p] != bindex[p] || r2[p] != br2[p]) {
      ADD_FAILURE() << "first mismatch: particle " << p / k << " slot " << p % k << ": tree (" << index[p]
                    << ", " << r2[p] << ") brute (" << bindex[p] << ", " << br2[p] << ")";
      break;
    }
}

void ExpectListsEqual(const NeighbourList &got, const NeighbourList &want) {
  ASSERT_EQ(got.size(), want.size());
  EXPECT_EQ(got.offset, want.offset);
  EXPECT_EQ(got.index, want.index);
  EXPECT_EQ(got.r2, want.r2);  // exact
}

TEST_P(NeighbourCase, KNearestAllMatchesBruteForce) {
  ExpectKNearestAllMatches(tree_, x_, box_, 32);
  ExpectKNearestAllMatches(tree_, x_, box_, 5);
  ExpectKNearestAllMatches(tree_, x_, box_, 1);
}

// The lists of a subset (every third particle, in reverse order) are the same rows of
// KNearestAll, bit for bit (sphark density on several ranks relies on it).
TEST_P(NeighbourCase, KNearestOfEqualsKNearestAllRows) {
  const PetscInt n = tree_.size(), k = std::min<PetscInt>(16, n);
  std::vector<PetscInt> index((size_t)n * k), which;
  std::vector<double> r2((size_t)n * k);
  ASSERT_EQ(tree_.KNearestAll(k, index.data(), r2.data()), 0);
  for (PetscInt i = n - 1; i >= 0; i -= 3) which.push_back(i);
  const PetscInt m = (PetscInt)which.size();
  std::vector<PetscInt> sindex((size_t)m * k, -7);
  std::vector<double> sr2((size_t)m * k, -7.0);
  ASSERT_EQ(tree_.KNearestOf(which.data(), m, k, sindex.data(), sr2.data()), 0);
  PetscInt mismatches = 0;
  for (PetscInt j = 0; j < m; ++j)
    for (PetscInt s = 0; s < k; ++s)
      mismatches += sindex[(size_t)j * k + s] != index[(size_t)which[j] * k + s] ||
                    sr2[(size_t)j * k + s] != r2[(size_t)which[j] * k + s];
  EXPECT_EQ(mismatches, 0);
}

TEST_P(NeighbourCase, WithinAllMatchesBruteForce) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  const double r0 = RadiusFor(box_, kN, 30.0);
  std::vector<double> radius(kN);
  for (double &h : radius) h = r0 * u(rng);
  NeighbourList list;
  ASSERT_EQ(tree_.WithinAll(radius.data(), &list), 0);
  ExpectListsEqual(list, BruteWithinAll(x_, box_, radius));
  // Average count near the target: the test is not vacuous.
  EXPECT_GT(list.index.size(), (size_t)kN * 10);
  // Reusing the list gives the same result.
  ASSERT_EQ(tree_.WithinAll(radius.data(), &list), 0);
  ExpectListsEqual(list, BruteWithinAll(x_, box_, radius));
}

// The symmetric lists (the Verlet lists): j in list(i) iff distance2 < max(R_i, R_j)^2, by index,
// from each version of the leaf kernel (AVX2 where the CPU has it, SSE2, scalar).
TEST_P(NeighbourCase, SymmetricWithinMatchesBruteForceInEveryKernel) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  const double r0 = RadiusFor(box_, kN, 30.0);
  std::vector<double> radius(kN);
  for (double &h : radius) h = r0 * u(rng);
  const std::vector<double> w = Wrapped(x_, box_);
  std::vector<PetscInt> want_offset{0}, want_index;
  for (PetscInt i = 0; i < kN; ++i) {
    for (PetscInt j = 0; j < kN; ++j) {
      const double r = std::max(radius[i], radius[j]);
      if (box_.distance2(&w[(size_t)i * box_.dim], &w[(size_t)j * box_.dim]) < r * r) want_index.push_back(j);
    }
    want_offset.push_back((PetscInt)want_index.size());
  }
  EXPECT_GT(want_index.size(), (size_t)kN * 10);  // not vacuous
  for (KdTree::PairKernel k : {KdTree::PairKernel::kBest, KdTree::PairKernel::kSse2, KdTree::PairKernel::kScalar}) {
    KdTree::UsePairKernel(k);
    sphark::UninitVector<PetscInt> offset, index;
    const PetscErrorCode ierr = tree_.SymmetricWithin(radius.data(), &offset, &index);
    KdTree::UsePairKernel(KdTree::PairKernel::kBest);
    ASSERT_EQ(ierr, 0);
    EXPECT_EQ(std::vector<PetscInt>(offset.begin(), offset.end()), want_offset) << "kernel " << (int)k;
    EXPECT_EQ(std::vector<PetscInt>(index.begin(), index.end()), want_index) << "kernel " << (int)k;
  }
}

// Arbitrary query points, some outside the box on every axis (far outside on periodic ones).
TEST_P(NeighbourCase, KNearestAtPointsMatchesBruteForce) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uo(-0.1, 1.1), up(-1.0, 2.0);  // open, periodic axes
  std::vector<double> scratch;
  int refused = 0;
  for (PetscInt k : {1, 7, 32}) {
    for (int trial = 0; trial < 100; ++trial) {
      double q[3];
      for (int a = 0; a < box_.dim; ++a) q[a] = box_.lo[a] + (box_.periodic[a] ? up(rng) : uo(rng)) * box_.len[a];
      std::vector<PetscInt> index(k, -1);
      std::vector<double> r2(k, -1);
      const PetscErrorCode ierr = tree_.KNearest(q, k, index.data(), r2.data(), scratch);
      const std::vector<Pair> want = BruteKNearest(x_, box_, q, k);
      // Far outside an open face the k-th neighbour can be beyond half a periodic side: refused.
      double half2 = std::numeric_limits<double>::infinity();
      for (int a = 0; a < box_.dim; ++a)
        if (box_.periodic[a]) half2 = std::min(half2, 0.25 * box_.len[a] * box_.len[a]);
      if (want[k - 1].first > half2) {
        ASSERT_EQ(ierr, PETSC_ERR_ARG_OUTOFRANGE);
        ++refused;
      } else {
        ASSERT_EQ(ierr, 0);
      }
      for (PetscInt a = 0; a < k; ++a) {
        ASSERT_EQ(index[a], want[a].second) << "k " << k << " trial " << trial << " slot " << a;
        ASSERT_EQ(r2[a], want[a].first) << "k " << k << " trial " << trial << " slot " << a;
      }
    }
  }
  EXPECT_LT(refused, 30);  // most queries are answered
}

TEST_P(NeighbourCase, ForEachWithinMatchesBruteForce) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-0.3, 1.3), ur(0.2, 2.0);
  const std::vector<double> w = Wrapped(x_, box_);
  const double r0 = RadiusFor(box_, kN, 30.0);
  std::vector<Pair> got;
  for (int trial = 0; trial < 200; ++trial) {
    double q[3], qw[3];
    for (int a = 0; a < box_.dim; ++a) {
      q[a] = box_.lo[a] + u(rng) * box_.len[a];
      qw[a] = box_.wrap(a, q[a]);
    }
    const double radius = r0 * ur(rng);
    got.clear();
    tree_.ForEachWithin(q, radius, [&got](PetscInt j, double r2) { got.emplace_back(r2, j); });
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got, BruteWithin(w, box_, qw, radius)) << "trial " << trial;
  }
}

// The search over the nodes a keep accepts: with the node minima of random per-point values and
// a keep that refuses the nodes whose minimum is at or above a threshold, exactly the points of
// the full search whose value is below it (a wanted point is never in a refused node); and some
// nodes are refused, or the test proves nothing.
TEST_P(NeighbourCase, ForEachWithinIfSkipsOnlyNodesWithoutWantedPoints) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-0.3, 1.3), ur(0.5, 2.0);
  std::uniform_int_distribution<int> level(0, 40);
  std::vector<int> value(kN);
  for (int &v : value) v = level(rng);
  std::vector<int> node_min;
  tree_.NodeMinimum(value.data(), &node_min);
  ASSERT_EQ((PetscInt)node_min.size(), tree_.nodes());
  EXPECT_EQ(node_min[0], *std::min_element(value.begin(), value.end()));
  const std::vector<double> w = Wrapped(x_, box_);
  const double r0 = RadiusFor(box_, kN, 30.0);
  std::int64_t refused = 0;
  for (int trial = 0; trial < 200; ++trial) {
    double q[3], qw[3];
    for (int a = 0; a < box_.dim; ++a) {
      q[a] = box_.lo[a] + u(rng) * box_.len[a];
      qw[a] = box_.wrap(a, q[a]);
    }
    const double radius = r0 * ur(rng);
    const int below = 1 + trial % 8;
    std::vector<Pair> got, want;
    tree_.ForEachWithinIf(
        q, radius,
        [&](PetscInt node) {
          refused += node_min[node] >= below;
          return node_min[node] < below;
        },
        [&](PetscInt j, double r2) {
          if (value[j] < below) got.emplace_back(r2, j);
        });
    for (const Pair &p : BruteWithin(w, box_, qw, radius))
      if (value[p.second] < below) want.push_back(p);
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got, want) << "trial " << trial;
  }
  EXPECT_GT(refused, 0);
}

// One and two threads give identical results (and the tree built with either is equivalent).
TEST_P(NeighbourCase, ThreadCountDoesNotChangeResults) {
  const int saved = omp_get_max_threads();
  const PetscInt k = 32;
  std::vector<double> radius(kN, RadiusFor(box_, kN, 25.0));
  std::vector<PetscInt> index[2];
  std::vector<double> r2[2];
  NeighbourList list[2];
  for (int run = 0; run < 2; ++run) {
    omp_set_num_threads(run + 1);
    KdTree tree;
    ASSERT_EQ(tree.Build(x_.data(), kN, box_.dim, box_), 0);
    index[run].assign((size_t)kN * k, -1);
    r2[run].assign((size_t)kN * k, -1);
    ASSERT_EQ(tree.KNearestAll(k, index[run].data(), r2[run].data()), 0);
    ASSERT_EQ(tree.WithinAll(radius.data(), &list[run]), 0);
  }
  omp_set_num_threads(saved);
  EXPECT_EQ(index[0], index[1]);
  EXPECT_EQ(r2[0], r2[1]);
  ExpectListsEqual(list[1], list[0]);
}

INSTANTIATE_TEST_SUITE_P(Boxes, NeighbourCase, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case> &info) { return std::string(info.param.name); });

// --- Ties ----------------------------------------------------------------------------------
// Integer lattices: every distance is exact, so shells are exact ties and k cuts through them;
// the particle order is shuffled so tree order and index order differ.
std::vector<double> Lattice(int dim, int side, unsigned seed) {
  PetscInt n = 1;
  for (int a = 0; a < dim; ++a) n *= side;
  std::vector<PetscInt> order(n);
  for (PetscInt i = 0; i < n; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), std::mt19937_64(seed));
  std::vector<double> x((size_t)n * dim);
  for (PetscInt i = 0; i < n; ++i) {
    PetscInt c = order[i];
    for (int a = 0; a < dim; ++a) {
      x[(size_t)i * dim + a] = (double)(c % side);
      c /= side;
    }
  }
  return x;
}

TEST(NeighbourTies, LatticeBreaksTiesByIndex) {
  struct {
    int dim, side;
    bool periodic;
  } cases[] = {{3, 13, true}, {3, 13, false}, {2, 50, true}, {2, 50, false}, {1, 2000, true}};
  for (const auto &c : cases) {
    SCOPED_TRACE("dim " + std::to_string(c.dim) + (c.periodic ? " periodic" : " open"));
    Box box;
    box.dim = c.dim;
    for (int a = 0; a < 3; ++a) {
      box.lo[a] = 0;
      box.len[a] = c.side;
      box.periodic[a] = c.periodic;
    }
    const std::vector<double> x = Lattice(c.dim, c.side, 5);
    const PetscInt n = (PetscInt)(x.size() / c.dim);
    KdTree tree;
    ASSERT_EQ(tree.Build(x.data(), n, c.dim, box), 0);
    // 3-D shells 1, 6, 12, 8, 6: k = 32 cuts the 2a shell, k = 10 the sqrt(2) a shell.
    ExpectKNearestAllMatches(tree, x, box, 32);
    ExpectKNearestAllMatches(tree, x, box, 10);
    ExpectKNearestAllMatches(tree, x, box, 4);
    // Radii on and between shells: strictly-less excludes a shell exactly at the radius.
    std::vector<double> radius(n);
    for (PetscInt i = 0; i < n; ++i) radius[i] = (i % 3 == 0) ? 2.0 : (i % 3 == 1 ? 2.5 : 1.0);
    NeighbourList list;
    ASSERT_EQ(tree.WithinAll(radius.data(), &list), 0);
    ExpectListsEqual(list, BruteWithinAll(x, box, radius));
    // Radius 1: only itself.
    for (PetscInt i = 2; i < n; i += 3) ASSERT_EQ(list.count(i), 1);
  }
}

// Coincident particles (every point twice, and a triple): all at r2 = 0 from each other, the
// particle itself still comes first, the others by index.
TEST(NeighbourTies, CoincidentParticlesSelfFirst) {
  Box box;
  box.dim = 2;
  box.periodic[0] = true;
  std::vector<double> base = RandomPoints(box, 1200, 3);
  std::vector<double> x;
  for (size_t p = 0; p < base.size(); p += 2) x.insert(x.end(), {base[p], base[p + 1]});
  for (size_t p = 0; p < base.size(); p += 2) x.insert(x.end(), {base[p], base[p + 1]});
  x.insert(x.end(), {base[0], base[1]});
  const PetscInt n = (PetscInt)(x.size() / 2);
  KdTree tree;
  ASSERT_EQ(tree.Build(x.data(), n, 2, box), 0);
  ExpectKNearestAllMatches(tree, x, box, 6);
  std::vector<PetscInt> index((size_t)n * 3);
  std::vector<double> r2((size_t)n * 3);
  ASSERT_EQ(tree.KNearestAll(3, index.data(), r2.data()), 0);
  EXPECT_EQ(index[(size_t)(n - 1) * 3 + 0], n - 1);  // the triple: itself, then 0 and 1200
  EXPECT_EQ(index[(size_t)(n - 1) * 3 + 1], 0);
  EXPECT_EQ(index[(size_t)(n - 1) * 3 + 2], 1200);
  EXPECT_EQ(r2[(size_t)(n - 1) * 3 + 2], 0.0);
  std::vector<double> radius(n, RadiusFor(box, n, 10));
  NeighbourList list;
  ASSERT_EQ(tree.WithinAll(radius.data(), &list), 0);
  ExpectListsEqual(list, BruteWithinAll(x, box, radius));
  for (PetscInt i = 0; i < n; ++i) ASSERT_EQ(list.index[list.offset[i]], i);
}

// Strongly varying density (tight clusters in a sparse background): the k-th distance of one
// particle is a poor prediction for the next, so KNearestAll's search often has to be redone.
TEST(NeighbourTies, ClusteredDensity) {
  for (bool periodic : {true, false}) {
    SCOPED_TRACE(periodic ? "periodic" : "open");
    Box box;
    box.dim = 3;
    box.lo[0] = -1;
    box.len[0] = 2;
    for (int a = 0; a < 3; ++a) box.periodic[a] = periodic;
    const PetscInt n = 3000;
    std::vector<double> x = RandomPoints(box, n, 17);
    std::mt19937_64 rng(18);
    std::normal_distribution<double> g(0.0, 1.0);
    const double centre[4][3] = {{-0.99, 0.5, 0.5}, {0.0, 0.01, 0.99}, {0.5, 0.5, 0.5}, {0.9, 0.2, 0.7}};
    for (PetscInt i = 0; i < n / 2; ++i) {
      const int c = (int)(i % 4);
      const double sigma = c == 2 ? 1e-4 : 5e-3;
      for (int a = 0; a < 3; ++a) x[(size_t)i * 3 + a] = box.wrap(a, centre[c][a] + sigma * g(rng));
      if (!periodic)
        for (int a = 0; a < 3; ++a)
          x[(size_t)i * 3 + a] = std::clamp(x[(size_t)i * 3 + a], box.lo[a], box.lo[a] + box.len[a]);
    }
    KdTree tree;
    ASSERT_EQ(tree.Build(x.data(), n, 3, box), 0);
    ExpectKNearestAllMatches(tree, x, box, 32);
    ExpectKNearestAllMatches(tree, x, box, 7);
    std::vector<double> radius(n);
    std::uniform_real_distribution<double> u(0.005, 0.15);
    for (double &h : radius) h = u(rng);
    NeighbourList list;
    ASSERT_EQ(tree.WithinAll(radius.data(), &list), 0);
    ExpectListsEqual(list, BruteWithinAll(x, box, radius));
  }
}

// k = n in an open box: everything, in order.
TEST(NeighbourTies, KEqualsNOpenBox) {
  Box box;
  box.dim = 3;
  const std::vector<double> x = RandomPoints(box, 60, 8);
  KdTree tree;
  ASSERT_EQ(tree.Build(x.data(), 60, 3, box), 0);
  ExpectKNearestAllMatches(tree, x, box, 60);
}

// A stride larger than the dimension (e.g. positions inside a larger record).
TEST(NeighbourTies, StrideLargerThanDimension) {
  Box box;
  box.dim = 2;
  box.periodic[0] = box.periodic[1] = true;
  const std::vector<double> x = RandomPoints(box, 2000, 21);
  std::vector<double> padded(2000 * 5, std::nan(""));
  for (int i = 0; i < 2000; ++i) {
    padded[i * 5] = x[i * 2];
    padded[i * 5 + 1] = x[i * 2 + 1];
  }
  KdTree tree;
  ASSERT_EQ(tree.Build(padded.data(), 2000, 5, box), 0);
  ExpectKNearestAllMatches(tree, x, box, 16);
}

// --- Errors ---------------------------------------------------------------------------------
// Records the message of the first (initial) error, to check what it names.
std::string g_message;
PetscErrorCode RecordingHandler(MPI_Comm, int, const char *, const char *, PetscErrorCode n, PetscErrorType p,
                                const char *mess, void *) {
  if (p == PETSC_ERROR_INITIAL) g_message = mess ? mess : "";
  return n;
}
struct RecordErrors {
  RecordErrors() {
    g_message.clear();
    PetscPushErrorHandler(RecordingHandler, nullptr);
  }
  ~RecordErrors() { PetscPopErrorHandler(); }
};

TEST(NeighbourErrors, BadK) {
  Box box;
  const std::vector<double> x = RandomPoints(box, 100, 1);
  KdTree tree;
  ASSERT_EQ(tree.Build(x.data(), 100, 3, box), 0);
  std::vector<PetscInt> index(100 * 101);
  std::vector<double> r2(100 * 101);
  std::vector<double> scratch;
  RecordErrors rec;
  EXPECT_EQ(tree.KNearestAll(0, index.data(), r2.data()), PETSC_ERR_ARG_OUTOFRANGE);
  EXPECT_NE(g_message.find("k = 0 must be between 1 and the number of particles 100"), std::string::npos)
      << g_message;
  EXPECT_EQ(tree.KNearestAll(101, index.data(), r2.data()), PETSC_ERR_ARG_OUTOFRANGE);
  EXPECT_EQ(tree.KNearestAll(-3, index.data(), r2.data()), PETSC_ERR_ARG_OUTOFRANGE);
  const double q[3] = {0.5, 0.5, 0.5};
  EXPECT_EQ(tree.KNearest(q, 0, index.data(), r2.data(), scratch), PETSC_ERR_ARG_OUTOFRANGE);
  EXPECT_EQ(tree.KNearest(q, 101, index.data(), r2.data(), scratch), PETSC_ERR_ARG_OUTOFRANGE);
  EXPECT_EQ(tree.KNearestAll(100, index.data(), r2.data()), 0);  // the limit itself is fine
}

TEST(NeighbourErrors, NonFiniteCoordinateNamesParticle) {
  Box box;
  box.dim = 2;
  box.periodic[1] = true;
  std::vector<double> x = RandomPoints(box, 3000, 2);
  x[2 * 1717 + 1] = std::nan("");
  x[2 * 2500] = std::numeric_limits<double>::infinity();
  KdTree tree;
  RecordErrors rec;
  EXPECT_EQ(tree.Build(x.data(), 3000, 2, box), PETSC_ERR_FP);
  EXPECT_NE(g_message.find("Particle 1717 "), std::string::npos) << g_message;
  EXPECT_NE(g_message.find("axis 1"), std::string::npos) << g_message;
  EXPECT_EQ(tree.size(), 0);
  x[2 * 1717 + 1] = 0.5;
  EXPECT_EQ(tree.Build(x.data(), 3000, 2, box), PETSC_ERR_FP);
  EXPECT_NE(g_message.find("Particle 2500 "), std::string::npos) << g_message;
  // A tree that failed to build refuses queries.
  std::vector<PetscInt> index(3000);
  std::vector<double> r2(3000);
  EXPECT_NE(tree.KNearestAll(1, index.data(), r2.data()), 0);
}

TEST(NeighbourErrors, BadBuildArguments) {
  Box box;
  const std::vector<double> x = RandomPoints(box, 10, 1);
  KdTree tree;
  RecordErrors rec;
  EXPECT_NE(tree.Build(x.data(), 0, 3, box), 0);
  EXPECT_NE(tree.Build(x.data(), 3, 2, box), 0);  // stride < dim
  Box b4 = box;
  b4.dim = 4;
  EXPECT_NE(tree.Build(x.data(), 2, 4, b4), 0);
  Box bz = box;
  bz.periodic[2] = true;
  bz.len[2] = 0;
  EXPECT_NE(tree.Build(x.data(), 10, 3, bz), 0);
  EXPECT_EQ(tree.Build(x.data(), 10, 3, box), 0);
}

// Radii and k-th distances beyond half a periodic side are refused; on open axes they are fine.
TEST(NeighbourErrors, BeyondHalfPeriodicBox) {
  Box box;
  box.dim = 3;
  box.len[0] = 2.0;
  box.len[1] = 1.0;  // the shortest periodic side: half is 0.5
  box.len[2] = 4.0;
  box.periodic[0] = box.periodic[1] = true;
  const PetscInt n = 2000;
  const std::vector<double> x = RandomPoints(box, n, 4);
  KdTree tree;
  ASSERT_EQ(tree.Build(x.data(), n, 3, box), 0);
  std::vector<double> radius(n, 0.5);
  NeighbourList list;
  EXPECT_EQ(tree.WithinAll(radius.data(), &list), 0);  // exactly half: allowed
  RecordErrors rec;
  radius[42] = 0.5000001;
  EXPECT_EQ(tree.WithinAll(radius.data(), &list), PETSC_ERR_ARG_OUTOFRANGE);
  EXPECT_NE(g_message.find("particle 42 "), std::string::npos) << g_message;
  EXPECT_NE(g_message.find("axis 1"), std::string::npos) << g_message;
  radius[42] = -1;
  EXPECT_EQ(tree.WithinAll(radius.data(), &list), PETSC_ERR_ARG_OUTOFRANGE);
  radius[42] = std::nan("");
  EXPECT_EQ(tree.WithinAll(radius.data(), &list), PETSC_ERR_ARG_OUTOFRANGE);
  // 2000 particles in a 2 x 1 x 4 box: the 150th neighbour is typically at ~0.52.
  std::vector<PetscInt> index((size_t)n * 150);
  std::vector<double> r2((size_t)n * 150);
  EXPECT_EQ(tree.KNearestAll(150, index.data(), r2.data()), PETSC_ERR_ARG_OUTOFRANGE);
  EXPECT_NE(g_message.find("150-th nearest neighbour of particle"), std::string::npos) << g_message;
  std::vector<double> scratch;
  const double q[3] = {0.1, 0.2, 0.3};
  EXPECT_EQ(tree.KNearest(q, 150, index.data(), r2.data(), scratch), PETSC_ERR_ARG_OUTOFRANGE);
  EXPECT_EQ(tree.KNearestAll(2, index.data(), r2.data()), 0) << g_message;
  // Open box: no limit.
  Box open = box;
  open.periodic[0] = open.periodic[1] = false;
  ASSERT_EQ(tree.Build(x.data(), n, 3, open), 0);
  EXPECT_EQ(tree.KNearestAll(150, index.data(), r2.data()), 0);
  std::vector<double> big(n, 10.0);
  EXPECT_EQ(tree.WithinAll(big.data(), &list), 0);
  EXPECT_EQ(list.index.size(), (size_t)n * n);
}

// --- Box::wrap ------------------------------------------------------------------------------
TEST(NeighbourBox, WrapStaysInsideAndKeepsInsidePoints) {
  Box box;
  box.dim = 1;
  box.periodic[0] = true;
  box.lo[0] = -0.3;
  box.len[0] = 0.7;
  const double hi = box.lo[0] + box.len[0];
  const double probes[] = {box.lo[0], std::nextafter(hi, 0.0), hi, std::nextafter(box.lo[0], -1.0), -1e-300,
                           1e300, -5.0, 123.456, std::nextafter(hi, 10.0)};
  for (double x : probes) {
    const double y = box.wrap(0, x);
    EXPECT_GE(y, box.lo[0]) << x;
    EXPECT_LT(y, hi) << x;
    if (x >= box.lo[0] && x < hi) EXPECT_EQ(y, x);
  }
}

}  // namespace
