// sphark/verlet_list.hpp — Verlet neighbour lists with a skin, reused while particles move.
//
// Verlet (1967, Phys. Rev. 159, 98): list for every particle the particles within its search
// radius R_a = (1 + skin) h_a at the time of the build, and reuse the lists while no pair can
// have come closer than the lists allow. With d_a the displacement of particle a since the
// build (of the unwrapped positions: an upper bound of the move on the torus) and d_max the
// largest, the triangle inequality gives r_ab(now) >= r_ab(build) - d_a - d_b, so list(a)
// holds every b with r_ab(now) < R_a - d_a - d_max: the "skin criterion" (Allen & Tildesley,
// Computer Simulation of Liquids, 1987, §5.3.1) with per-particle radii and displacements.
//
// The lists are symmetric, list(a) = {b : r_ab < max(R_a, R_b)} at the build (a included),
// so that both halves of an SPH pair sum — b inside h_a ("gather") and a inside h_b
// ("scatter") — are found in list(a) alone. Every list is sorted by particle index: a sum over
// a list filtered by a current distance criterion adds the same terms in the same order as a
// sum over the same criterion from any other (fresh) list, so results do not depend on when
// the lists were built. The k-d tree over the build positions is kept for the rare particle
// that needs more than its list (ForEachNear).
#pragma once

#include <petscsys.h>

#include <cstdint>
#include <vector>

#include "sphark/neighbours.hpp"

namespace sphark {

class VerletList {
 public:
  // Builds the k-d tree over n positions x (3 per particle, wrapped into the box); raw are the
  // same positions before wrapping (kept for MaxDisplacement). The lists are built by
  // BuildLists; in between, tree() answers k-NN queries at these positions.
  PetscErrorCode BuildTree(const double *x, const double *raw, PetscInt n, const Box &box);
  // Builds the lists with radii radius[0..n) over the positions of BuildTree.
  PetscErrorCode BuildLists(const double *radius);

  bool built() const { return built_; }
  void Invalidate() { built_ = false; }
  PetscInt size() const { return n_; }
  const KdTree &tree() const { return tree_; }
  const std::vector<double> &radius() const { return radius_; }
  PetscInt builds() const { return builds_; }

  // The displacement of every particle's unwrapped position raw (3 per particle) from that of
  // the build, into disp[0..n), and the largest: an upper bound of the distance moved on the
  // torus however far a particle went (a minimum-image displacement would read a move by a
  // whole period as none). Threaded.
  double Displacements(const double *raw, double *disp) const;

  // The radius within which list(a) holds every particle, once a has moved d_a and every
  // particle at most d_max: R_a - d_a - d_max, less a margin for the rounding of the distances.
  double Coverage(PetscInt a, double d_a, double d_max) const {
    return radius_[a] * (1 - 1e-9) - (d_a + d_max) * (1 + 1e-9) - margin_;
  }

  // list(a): begin and end in the index array.
  const PetscInt *begin(PetscInt a) const { return index_.data() + offset_[a]; }
  const PetscInt *end(PetscInt a) const { return index_.data() + offset_[a + 1]; }
  PetscInt offset(PetscInt a) const { return offset_[a]; }
  PetscInt entries() const { return offset_.empty() ? 0 : offset_[n_]; }
  // Calls visit(j) for a superset of the particles j within `radius` of particle a at
  // positions displaced by at most d_max from the build (every j with r_aj(now) < radius), in
  // any order: a query of the kept tree at the build position of a.
  template <class Visit>
  void ForEachNear(PetscInt a, double radius, double d_max, Visit &&visit) const {
    tree_.ForEachWithin(&x0_[3 * (size_t)a], radius + 2 * d_max * (1 + 1e-9) + margin_ + 1e-9 * radius,
                        [&](PetscInt j, double) { visit(j); });
  }
  // The same with a's own displacement d_a (every j with r_aj(now) < radius lies within
  // radius + d_a + d_j of a at the build), over the tree nodes keep(node) accepts (the nodes of
  // tree().NodeMinimum).
  template <class Keep, class Visit>
  void ForEachNearIf(PetscInt a, double radius, double d_a, double d_max, Keep &&keep, Visit &&visit) const {
    tree_.ForEachWithinIf(&x0_[3 * (size_t)a], radius + (d_a + d_max) * (1 + 1e-9) + margin_ + 1e-9 * radius, keep,
                          [&](PetscInt j, double) { visit(j); });
  }

 private:
  Box box_;
  PetscInt n_ = 0;
  bool built_ = false;
  PetscInt builds_ = 0;
  double margin_ = 0;            // absolute rounding margin of Coverage (box size x 1e-14)
  KdTree tree_;                  // over the build positions
  std::vector<double> x0_;       // build positions, 3 per particle
  std::vector<double> raw0_;     // the same unwrapped
  std::vector<double> radius_;   // R_a
  UninitVector<PetscInt> offset_, index_;  // the lists, CSR, in tree order
};

}  // namespace sphark
