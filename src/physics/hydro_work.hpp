// Helpers private to the passes of the SPH right-hand side (src/physics/*.cpp and the schemes'
// passes in src/physics/schemes/): work-array growth, the parallel threshold, the dispatch
// of a pass to its compile-time kernel profile (src/kernels/kernel_fixed.hpp), and the list
// distances of the density pass (Hydro::ListR).
#pragma once

#include <petscsys.h>

#include <cstddef>
#include <type_traits>
#include <utility>
#include <vector>

#include "kernels/kernel_fixed.hpp"
#include "physics/hydro_geometry.hpp"
#include "util/target_clones.hpp"
#include "sphark/hydro.hpp"
#include "sphark/kernel.hpp"

namespace sphark {

// Below this many particles the pair passes run on one thread: a parallel region (a few
// microseconds) costs more than it saves. A pass costs about a microsecond per particle or more
// (its list of ~50-300 entries), so 512 particles are worth a second thread: with 4096, an
// individual-time-step run (kdkbins) ran a quarter of its force work on one thread (the ticks
// with fewer due particles; Sedov 3-D 32^3, docs/multirate.md, "The shipped options").
inline constexpr PetscInt kMinParallelForces = 512;

// Grows v to at least n elements (never shrinks: no clearing per call).
template <class T>
inline T *Room(std::vector<T> &v, size_t n) {
  if (v.size() < n) v.resize(n);
  return v.data();
}

// fn.template operator()<D, Profile>() for the kernel's table entry and dimension dim, the
// profile a compile-time type: passes bind their instantiation once (at Hydro::Setup).
template <class Fn>
inline void DispatchKernel(const Kernel &kernel, int dim, Fn &&fn) {
  const std::size_t index = &kernel.shape() - detail::KernelTable().data();
  auto bind = [&]<int D, std::size_t... I>(std::integral_constant<int, D>, std::index_sequence<I...>) {
    (void)((index == I ? (fn.template operator()<D, ProfileFor<I, D>>(), true) : false) || ...);
  };
  constexpr auto entries = std::make_index_sequence<kKernelTableSize>();
  switch (dim) {
    case 1: bind(std::integral_constant<int, 1>(), entries); break;
    case 2: bind(std::integral_constant<int, 2>(), entries); break;
    default: bind(std::integral_constant<int, 3>(), entries); break;
  }
}

template <int D>
const double *Hydro::ListR(PetscInt a, int thread) {
  if (list_r_valid_) return &list_r_[verlet_.offset(a)];
  ThreadWork &w = work_[thread];
  const PetscInt *list = verlet_.begin(a);
  const size_t len = verlet_.end(a) - list;
  double *r = Room(w.list_r, len);
  ListDistancesT<D>(box_, &xw_[3 * (size_t)a], xw_.data(), list, len, r);
  return r;
}

}  // namespace sphark
