// sphark/distributed_hydro.hpp — the SPH right-hand side over MPI ranks: recursive-bisection
// decomposition, ghost particles through a PetscSF, results independent of the rank count.
//
// Decomposition (DecomposeByOrb, what SetUp and Migrate use). The particles and the ranks are
// halved recursively along the longest axis at the share of the weight per particle (its
// measured cost, or 1): orthogonal recursive bisection (Berger & Bokhari 1987, IEEE Trans.
// Comput. C-36, 570), so every rank's region is a box cut by planes. The first version's
// decomposition is kept beside it (DecomposeByKey): particles ordered along a Morton
// (Z-order) curve of their positions (Warren & Salmon 1993, Supercomputing '93, 12; as
// GADGET-2, Springel 2005, MNRAS 364, 1105, §5, with Peano-Hilbert keys), each rank owning one
// contiguous range of that order cut at equal shares of the weight; its pieces are ragged
// (docs/parallel.md). Within a rank the particles keep their global index order.
//
// Ghosts (DistributedHydro). Every particle has a global index (its place in the one-rank
// order). A rank's local set is its owned particles plus copies of the other ranks' particles
// that can pair with them ("ghosts"), sorted by global index: the lists of the local Hydro are
// then sorted by global index, and every sum of F runs over the same terms in the same order as
// on one rank. The ghost pattern is a PetscSF whose roots are the owned particles (in the
// state Vec's order) and whose leaves are the local set (owned ones included, so one broadcast
// also permutes); it is built when
//   * the state has moved so far that a ghost layer of radius R_b = (1 + skin) h_b + m around
//     each particle (m: room for ~16 calls at the recent pace, at most h_b), and max_a R_a
//     around each rank's bounding box, may no longer cover the pairs:
//     with D the largest displacement of any particle since the build (an MPI max), the layer
//     is valid while h_a + 2 D < R_a for every particle (triangle inequality on the torus);
//   * or the h just solved breaks that bound (then the evaluation is repeated on a new pattern).
// Between builds every F broadcasts the state (bs values per ghost), then, after the density
// pass, each ghost's h, rho, Omega from its owner (3 values), with a viscosity switch its
// factor (1 value: Balsara's, or alpha times it with cullen-dehnen), and with the time-dependent
// switch, after the force pass, its acceleration (3 values: the switch's rate reads the
// neighbours' div a). The conductivity switch (sphenix) needs nothing more: its alpha_u is in
// the state rows. Exports are decided by the owner against every rank's bounding box
// (O(n_owned x ranks) at a build).
//
// Rank independence: the pair sums are ordered by global index, so they are those of one rank
// bit for bit given the same h; the h solve starts its Newton iterations from guesses along the
// local set's curve, so h agrees with one rank's to the h tolerance (-sph_h_tol, 1e-13
// relative), not bit for bit; the integrators' norms are MPI sums in rank order. Final states
// agree to ~1e-12 relative (tests/test_parallel.cpp), not bit for bit.
//
// Errors: a failure on one rank inside F is agreed on collectively (an MPI max of the error
// flags) before the next collective call, so every rank returns an error and none hangs.
#pragma once

#include <petscsf.h>

#include <cstdint>
#include <vector>

#include "sphark/active_physics.hpp"
#include "sphark/hydro.hpp"

namespace sphark {

// Morton keys of n points (3 values each): 21 bits per axis, one scale for all axes (the
// longest extent of the positions' bounding box), so the curve's cells are cubes.
std::vector<std::uint64_t> MortonKeys(const double *x, PetscInt n, int dim);

// The same over the bounding box lo..hi (dim values each; scale from its longest extent): keys
// comparable between calls.
std::vector<std::uint64_t> MortonKeys(const double *x, PetscInt n, int dim, const double *lo, const double *hi);

// The owner rank (0..size-1) of every particle: the order by (key, index) cut at equal shares
// of the total weight (a particle goes where the middle of its weight falls).
PetscErrorCode AssignOwners(int size, const std::vector<std::uint64_t> &keys,
                            const std::vector<double> &weight, std::vector<int> *owner);

// The global indices this rank owns (ascending): ranges of the order by (key, index) cut at
// equal shares of the total weight (weight empty: 1 per particle). Every rank passes the same
// keys and weights (all N particles).
PetscErrorCode DecomposeByKey(MPI_Comm comm, const std::vector<std::uint64_t> &keys,
                              const std::vector<double> &weight, std::vector<PetscInt> *mine);

// The owner rank of every particle by orthogonal recursive bisection (src/parallel/orb.cpp):
// the particles (wrapped positions xw, 3 values each) and the ranks are halved recursively,
// the particles along the longest axis of their bounding box at the share of the weight (1
// per particle when empty) of the first half of the ranks (a particle goes where the middle of
// its weight falls; ties in the coordinate by index). Each rank's region is a box cut by
// planes. On a periodic axis the two planes of the first cut go where an estimate of the
// ghosts they make is least (64 positions tried). A pure function of its inputs: every rank
// computes the same owners.
PetscErrorCode AssignOwnersOrb(int size, const Box &box, const double *xw, PetscInt n,
                               const std::vector<double> &weight, std::vector<int> *owner);

// The global indices this rank owns (ascending) by AssignOwnersOrb over the communicator's
// ranks. Every rank passes the same positions and weights (all N particles).
PetscErrorCode DecomposeByOrb(MPI_Comm comm, const Box &box, const double *xw, PetscInt n,
                              const std::vector<double> &weight, std::vector<PetscInt> *mine);

// Relative margin of the ghost layers' tests (rounding of the distances).
inline constexpr double kGhostMargin = 1e-9;

// A ghost pattern: the local set (this rank's owned particles and copies of the other ranks'
// particles within reach), sorted by global index, and the PetscSF that fills it (roots: the
// owned particles in their order; leaves: the local set, the owned ones included).
struct GhostPattern {
  GhostPattern() = default;
  GhostPattern(const GhostPattern &) = delete;
  GhostPattern &operator=(const GhostPattern &) = delete;
  ~GhostPattern() {
    PetscBool finalised = PETSC_FALSE;
    (void)PetscFinalized(&finalised);
    if (!finalised) (void)PetscSFDestroy(&sf);
  }
  PetscSF sf = nullptr;
  std::vector<std::int64_t> gid;       // global index of each local particle (ascending)
  std::vector<PetscInt> owned_local;   // local index of owned particle i
  double bounds[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // this rank's box (lo, hi), largest radius, count
  double layer_min = 0;                          // the smallest radius of this rank's particles
};

// Builds p for the owned particles at wrapped positions xw (3 values each), layer radii radius
// and global indices gid (one each). Each rank groups its particles in a tree of boxes (its
// bounding box halved at the median along the longest axis, 7 levels, boxes of at least 16
// particles), each box B with the largest radius R_B of its particles; owned particle b is a
// ghost on rank r when the minimum-image distance from b to one of r's leaf boxes is below
// max(R_B, R_b). So every particle within R_a of an owned particle a is in a's local set
// (|x_b - x_a| >= dist(b, B) for the leaf B holding a, and R_a <= R_B): the layer follows each
// region's own radius and the particles' actual extent, not one box and radius per rank. One
// MPI_Allgather of the trees (255 boxes of 8 doubles per rank), an MPI_Alltoall and
// MPI_Alltoallv of the exports, a PetscSFSetUp. Collective.
PetscErrorCode BuildGhostPattern(MPI_Comm comm, const Box &box, const double *xw,
                                 const std::vector<double> &radius, const std::vector<std::int64_t> &gid,
                                 GhostPattern *p);
// The same for a sum that only gathers (each owned a needs every particle within R_a, and no
// one needs a for its radius: the k-NN search of `sphark density`), exactly: every rank sends
// the others whose bounding box its particle's ball reaches the query (x_a, R_a), and each
// answers with its particles within R_a (a tree query), so a rank imports the union of its
// balls and no more. One MPI_Allgather of the boxes (7 doubles per rank), two MPI_Alltoall and
// MPI_Alltoallv (the queries, the exports), a PetscSFSetUp. Collective.
PetscErrorCode BuildGatherPattern(MPI_Comm comm, const Box &box, const double *xw,
                                  const std::vector<double> &radius, const std::vector<std::int64_t> &gid,
                                  GhostPattern *p);

class DistributedHydro {
 public:
  DistributedHydro() = default;
  ~DistributedHydro();
  DistributedHydro(const DistributedHydro &) = delete;
  DistributedHydro &operator=(const DistributedHydro &) = delete;

  // local: the Hydro that evaluates the local set (set up here at every pattern build). The
  // owned particles: masses and global indices (ascending), in the state Vec's order.
  PetscErrorCode Setup(MPI_Comm comm, Hydro *local, const HydroOptions &opts, const Box &box,
                       const StateLayout &layout, const std::vector<double> &mass,
                       const std::vector<std::int64_t> &gid);

  // F for the owned rows: y and f hold n_owned * bs values. Collective.
  PetscErrorCode Rhs(const double *y, double *f);
  // h, rho, Omega, P, c (and v_sig of the last Rhs) of the owned particles at y. Collective.
  PetscErrorCode Auxiliaries(const double *y, HydroAuxiliaries *aux);
  // h, rho, Omega, P, c and v_sig of the owned particles at the last Rhs (no evaluation).
  void LastAuxiliaries(HydroAuxiliaries *aux) const;
  // The CFL limit cfl * min h / v_sig over all ranks. Collective.
  PetscErrorCode CflTimeStep(const double *y, double *dt);

  // F on an active subset of the owned particles (src/parallel/distributed_active.cpp), as
  // Hydro::RhsActive with others_in_f: rows active[0..k) (owned indices, ascending) of f (the
  // owned rows) at y; the other rows hold each particle's derivatives of its last update and
  // are left as they are. The active particles and their list members, on every rank, are
  // marked, the marks collected on the owners (a PetscSF reduction), and each owner solves h
  // and rho of its marked particles from their last h; then the ghosts' h, rho, Omega (and
  // switch factors, and with cullen-dehnen the rows' accelerations) from their owners, and the
  // force pass of the active ones. The first call (no h yet) is a full evaluation. Collective.
  PetscErrorCode RhsActive(const double *y, const PetscInt *active, PetscInt k, double *f,
                           Hydro::ActiveCost *cost);
  double h(PetscInt i) const { return h_own_[i]; }          // owned particle i, last solve
  double v_sig(PetscInt i) const { return v_sig_own_[i]; }  // owned particle i, last force pass
  // The neighbour reductions of include/sphark/active_physics.hpp over the local set of the
  // last RhsActive (values to the ghosts by a broadcast, back to the owners by a reduction).
  PetscErrorCode PartnerMax(const int *value, const PetscInt *targets, PetscInt k, int *out);
  PetscErrorCode PartnerMark(const PetscInt *sources, PetscInt k, char *mark);
  PetscErrorCode SpreadMax(const int *value, const int *floor, const PetscInt *sources, PetscInt k, int *out,
                           std::vector<PetscInt> *touched);
  // -ts_type mprk's buffer (src/problem/problem_mprk.cpp): mark[b] = 1 for every owned b whose
  // kernel reaches a source a (r_ab < h_b, Hydro::scatter's relation, a itself included), the
  // sources on any rank (sources[0..k) this rank's, owned indices), at the positions and h of
  // the last full Rhs; mark: one per owned particle, left as it is elsewhere
  // (src/parallel/distributed_scatter_mark.cpp). Collective.
  PetscErrorCode ScatterMark(const PetscInt *sources, PetscInt k, char *mark);
  MPI_Comm comm() const { return comm_; }
  const StateLayout &layout() const { return layout_; }
  const HydroOptions &options() const { return opts_; }
  int dim() const { return box_.dim; }
  // A new -sph_cfl after Setup (-ts_type auto's multirate choice).
  void SetCfl(double cfl) { opts_.cfl = cfl; }
  // The local sets hold every particle within reach x h of an owned one (1: the pairs of F;
  // kdkbins: kWakeReach, the wake-up's relation, include/sphark/active_physics.hpp).
  void SetReach(double reach) { reach_ = reach; }

  // After a migration (the owned set changed with Setup): the owned particles' last h, so the
  // first pattern is built around them.
  void SetSmoothingLengths(const std::vector<double> &h) {
    if ((PetscInt)h.size() == n_own_) h_own_ = h, have_h_ = true;
  }
  const std::vector<double> &smoothing_lengths() const { return h_own_; }  // of the owned, last F
  // The measured cost of each owned particle at the last F: its Verlet-list length (the pairs
  // its density and force sums visit), 1 before any F.
  std::vector<double> Costs() const;

  // The local set of the last evaluation (for the implicit physics,
  // include/sphark/distributed_implicit.hpp): its size, the local index of each owned
  // particle, the Hydro that evaluated it, and the number of evaluations so far (the same on
  // every rank). Owned rows (bs values each, or one value each) to the local set through the
  // pattern. Collective.
  PetscInt local_size() const { return n_loc_; }
  const std::vector<PetscInt> &owned_local() const { return owned_local_; }
  Hydro *local_hydro() const { return local_; }
  PetscInt evaluations() const { return evaluations_; }
  PetscErrorCode BroadcastRows(const double *own, double *loc) { return Broadcast(unit_state_, own, loc); }
  PetscErrorCode BroadcastValues(const double *own, double *loc) { return Broadcast(MPI_DOUBLE, own, loc); }

  // Statistics (never change a result).
  PetscInt owned() const { return n_own_; }
  PetscInt ghosts() const { return n_loc_ - n_own_; }
  PetscInt pattern_builds() const { return builds_; }
  double eta() const { return eta_; }
  // Bytes this rank received per F in the last evaluation (state + auxiliaries of its ghosts).
  double ghost_bytes_per_rhs() const;
  // Prints (on rank 0 of the communicator) ranks, owned and ghost counts (min/max/total), the
  // ghost fraction, pattern builds and bytes per F; per_rank: every rank's owned and ghost
  // counts, bounding box and layer radius at the last build (the inputs of the cost model in
  // docs/parallel.md). Collective.
  PetscErrorCode View(bool per_rank) const;

 private:
  PetscErrorCode EnsurePattern(const double *y, double *D);
  // Values per ghost of the IAD exchange: C_a (9) and with -sph_av_reconstruct (grad v)_a (9).
  int IadValues() const { return opts_.scheme == Scheme::kIad ? (opts_.av_reconstruct ? 18 : 9) : 0; }
  PetscErrorCode Evaluate(const double *y, double *f, bool forces);
  PetscErrorCode BuildPattern(const double *y, const std::vector<double> &radius);
  PetscErrorCode Broadcast(MPI_Datatype unit, const void *root, void *leaf);
  // Every rank learns whether any rank failed (ierr != 0) or flagged; returns the collective
  // error (the failing rank's own, a short one on the others).
  PetscErrorCode Agree(PetscErrorCode ierr, const char *what);
  // After the force pass of the local rows set[0..k): the switches' rates of those rows, the
  // ghosts' accelerations first from their owners (the switch's div a). Nothing without an
  // evolving switch. Collective.
  PetscErrorCode SwitchRates(const PetscInt *set, PetscInt k);
  // The ghosts' h, rho and Omega from their owners (after the owners' h solve). Collective.
  PetscErrorCode BroadcastDensities();

  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
  Hydro *local_ = nullptr;
  HydroOptions opts_;
  Box box_;
  StateLayout layout_;
  double factor_ = 1.3;  // R = factor h
  double reach_ = 1;      // ... times reach (SetReach)
  double eta_ = 2.2;      // h = eta (m / rho)^(1/d)
  PetscInt n_own_ = 0, n_loc_ = 0;
  std::vector<double> mass_own_;
  std::vector<std::int64_t> gid_own_;
  std::vector<double> h_own_, v_sig_own_;  // of the last evaluation
  bool have_h_ = false;
  // The pattern.
  PetscSF sf_ = nullptr;
  MPI_Datatype unit_state_ = MPI_DATATYPE_NULL, unit3_ = MPI_DATATYPE_NULL;
  MPI_Datatype unit_iad_ = MPI_DATATYPE_NULL;  // -sph_scheme iad: C_a (and (grad v)_a), 9 (18) values
  std::vector<PetscInt> owned_local_;   // local index of owned particle i
  std::vector<double> radius0_;         // R_i of the owned at the build
  std::vector<double> x0_;              // their unwrapped positions at the build (dim each)
  bool built_ = false;
  bool estimated_ = false;  // built before any h was known
  PetscInt builds_ = 0;
  PetscInt evaluations_ = 0;  // Evaluate calls that completed the density pass
  double bounds_[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // this rank's box (lo, hi) and largest R at the build
  double layer_min_ = 0;                         // and its smallest R
  PetscInt calls_ = 0;          // evaluations since the build
  double move_per_call_ = 0;    // largest displacement per evaluation over the last pattern
  // Work arrays.
  std::vector<double> y_loc_, f_loc_, send3_, recv3_, send1_, recv1_, f_scratch_, send_iad_, recv_iad_;
  std::vector<double> last_y_;
  bool last_valid_ = false;
  // RhsActive's: marks of the local set and of the owned, the local indices of the active and
  // of the owned marked ones, of the marked local set; the integers of the reductions.
  std::vector<int> mark_loc_, mark_own_, int_loc_, int_own_, floor_loc_, source_value_;
  std::vector<PetscInt> source_loc_;
  std::vector<PetscInt> active_loc_, solve_loc_, set_loc_;
};

// The physics of individual time steps (include/sphark/active_physics.hpp) over the ranks.
class DistributedActivePhysics : public ActivePhysics {
 public:
  explicit DistributedActivePhysics(DistributedHydro *d) : d_(d) {}
  MPI_Comm comm() const override { return d_->comm(); }
  PetscInt size() const override { return d_->owned(); }
  const StateLayout &layout() const override { return d_->layout(); }
  const HydroOptions &options() const override { return d_->options(); }
  int dim() const override { return d_->dim(); }
  PetscErrorCode RhsActive(const double *y, const PetscInt *active, PetscInt k, double *f,
                           Hydro::ActiveCost *cost) override {
    return d_->RhsActive(y, active, k, f, cost);
  }
  PetscErrorCode Rhs(const double *y, double *f) override { return d_->Rhs(y, f); }
  double h(PetscInt a) const override { return d_->h(a); }
  double v_sig(PetscInt a) const override { return d_->v_sig(a); }
  PetscErrorCode PartnerMax(const int *value, const PetscInt *targets, PetscInt k, int *out) override {
    return d_->PartnerMax(value, targets, k, out);
  }
  PetscErrorCode PartnerMark(const PetscInt *sources, PetscInt k, char *mark) override {
    return d_->PartnerMark(sources, k, mark);
  }
  PetscErrorCode SpreadMax(const int *value, const int *floor, const PetscInt *sources, PetscInt k, int *out,
                           std::vector<PetscInt> *touched) override {
    return d_->SpreadMax(value, floor, sources, k, out, touched);
  }

 private:
  DistributedHydro *d_;
};

}  // namespace sphark
