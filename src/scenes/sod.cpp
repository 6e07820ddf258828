// The Sod (1978, J. Comput. Phys. 27, 1) shock tube, in the geometry of SWIFT's SodShock_1D and
// SodShock_3D examples so that figures compare directly with that code:
//   1-D  periodic x in [0, 2); 8/9 of the particles at x_i = (i + 1/2)/nL in [0, 1) and 1/9 at
//        1 + (j + 1/2)/nR in [1, 2); -scene_n sets the total (900 by default).
//   3-D  periodic box 2 x 0.5 x 0.5; simple cubic lattices, spacing dL = 0.5/nL on the left,
//        2 dL on the right; -scene_nl sets nL (32: N = 2 nL^3 + nL^3/4).
// The spacings are fixed; the masses follow the densities, m = rho (volume per particle), so
// they are equal for the default 1/8 ratio and any -scene_rho_l/-scene_rho_r is honoured (unequal
// masses otherwise, e.g. the 1000:1 tube of the stress tests).
// Left rho = 1, P = 1; right rho = 0.125, P = 0.1; v = 0; t_end = 0.2. The exact solution is
// the Riemann problem at the interface x = 1 (Toro 2009, §4); L1 norms over |x - 1| < 0.5.
#include <cmath>
#include <string>

#include "sphark/riemann.hpp"
#include "sphark/scene.hpp"

namespace sphark {
namespace {

class SodScene : public Scene {
 public:
  explicit SodScene(int dim) : dim_(dim) {}
  const char *name() const override { return dim_ == 1 ? "sod1d" : "sod3d"; }
  double ExpectedParticles() const override { return dim_ == 1 ? (double)n_ : 2.25 * std::pow((double)nl_, 3); }
  double EndTime() const override { return 0.2; }

  PetscErrorCode SetFromOptions() override {
    PetscFunctionBeginUser;
    PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Sod shock tube scene", "scene");
    if (dim_ == 1)
      PetscCall(PetscOptionsInt("-scene_n", "Number of particles (8/9 left, 1/9 right; 900 as in SWIFT's SodShock_1D)", "", n_, &n_, nullptr));
    else
      PetscCall(PetscOptionsInt("-scene_nl", "Particles per 0.5 along each axis on the left (N = 2 nL^3 + nL^3/4)", "", nl_, &nl_, nullptr));
    PetscCall(PetscOptionsReal("-scene_rho_l", "Left density", "", left_.rho, &left_.rho, nullptr));
    PetscCall(PetscOptionsReal("-scene_p_l", "Left pressure", "", left_.p, &left_.p, nullptr));
    PetscCall(PetscOptionsReal("-scene_rho_r", "Right density (the particle masses follow: equal for the 1/8 ratio)", "", right_.rho, &right_.rho, nullptr));
    PetscCall(PetscOptionsReal("-scene_p_r", "Right pressure", "", right_.p, &right_.p, nullptr));
    PetscOptionsEnd();
    PetscCheck(left_.rho > 0 && right_.rho > 0 && left_.p > 0 && right_.p > 0, PETSC_COMM_WORLD,
               PETSC_ERR_ARG_OUTOFRANGE, "Sod: densities and pressures must be positive");
    if (dim_ == 1)
      PetscCheck(n_ >= 18 && n_ % 9 == 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
                 "-scene_n %" PetscInt_FMT " must be a multiple of 9 (8/9 left, 1/9 right), at least 18", n_);
    else
      PetscCheck(nl_ >= 4 && nl_ % 2 == 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
                 "-scene_nl %" PetscInt_FMT " must be even and at least 4", nl_);
    PetscFunctionReturn(0);
  }

  PetscErrorCode Initialise(const HydroOptions &opts, HydroInitialState *s) override {
    PetscFunctionBeginUser;
    ParticleSet &p = s->parts;
    Box &box = p.box;
    box.dim = dim_;
    const double len[3] = {2.0, 0.5, 0.5};
    for (int k = 0; k < 3; ++k) {
      box.lo[k] = 0;
      box.len[k] = k < dim_ ? len[k] : 0;
      box.periodic[k] = k < dim_;
    }
    // Positions: the left lattice in [0, 1), the right one (spacing x2) in [1, 2).
    std::vector<double> x;
    auto lattice = [&](PetscInt nx, PetscInt nyz, double x0) {
      const double dx = 1.0 / nx;
      for (PetscInt i = 0; i < nx; ++i)
        for (PetscInt j = 0; j < (dim_ == 3 ? nyz : 1); ++j)
          for (PetscInt k = 0; k < (dim_ == 3 ? nyz : 1); ++k) {
            x.push_back(x0 + (i + 0.5) * dx);
            x.push_back(dim_ == 3 ? (j + 0.5) * dx : 0.0);
            x.push_back(dim_ == 3 ? (k + 0.5) * dx : 0.0);
          }
    };
    double mass_l, mass_r;  // rho times the volume per particle of each lattice
    PetscInt n_left;
    if (dim_ == 1) {
      n_left = n_ / 9 * 8;
      lattice(n_left, 1, 0.0);
      lattice(n_ / 9, 1, 1.0);
      mass_l = left_.rho / n_left;
      mass_r = right_.rho / (n_ / 9);
    } else {
      lattice(2 * nl_, nl_, 0.0);
      n_left = 2 * nl_ * nl_ * nl_;
      lattice(nl_, nl_ / 2, 1.0);
      mass_l = left_.rho * 0.25 / n_left;
      mass_r = right_.rho * 0.25 / (nl_ * nl_ * nl_ / 4);
    }
    const PetscInt n = (PetscInt)(x.size() / 3);
    p.resize(n);
    p.x = x;
    const double gm1 = opts.gamma - 1;
    s->velocity.assign(3 * (size_t)n, 0.0);
    s->energy.resize(n);
    s->density.clear();  // the continuity equation starts from the summation density
    for (PetscInt a = 0; a < n; ++a) {
      p.mass[a] = a < n_left ? mass_l : mass_r;
      const GasState &st = a < n_left ? left_ : right_;
      s->energy[a] = st.p / (gm1 * st.rho);
    }
    PetscFunctionReturn(0);
  }

  PetscErrorCode Errors(const HydroOptions &opts, const HydroSnapshotView &v,
                        std::vector<std::pair<std::string, double>> *errors) override {
    PetscFunctionBeginUser;
    errors->clear();
    if (!(v.time > 0)) PetscFunctionReturn(0);
    RiemannExact exact;
    PetscCall(RiemannExact::Create(left_, right_, opts.gamma, &exact));
    double l1_rho = 0, l1_v = 0, l1_p = 0;
    PetscInt count = 0;
    for (PetscInt a = 0; a < v.parts->size(); ++a) {
      const double x = v.parts->x[3 * (size_t)a];
      if (std::fabs(x - 1.0) >= 0.5) continue;
      const GasState e = exact.Sample(x, v.time, 1.0);
      l1_rho += std::fabs(v.aux->rho[a] - e.rho);
      l1_v += std::fabs((*v.velocity)[3 * (size_t)a] - e.u);
      l1_p += std::fabs(v.aux->pressure[a] - e.p);
      ++count;
    }
    *errors = {{"L1(rho)", l1_rho / count}, {"L1(v)", l1_v / count}, {"L1(P)", l1_p / count}};
    PetscFunctionReturn(0);
  }

  SnapshotParameters Parameters() const override {
    return {{"scene", name()},
            {"scene_n", std::to_string(dim_ == 1 ? n_ : 2 * nl_ * nl_ * nl_ + nl_ * nl_ * nl_ / 4)},
            {"scene_rho_l", std::to_string(left_.rho)}, {"scene_p_l", std::to_string(left_.p)},
            {"scene_rho_r", std::to_string(right_.rho)}, {"scene_p_r", std::to_string(right_.p)},
            {"scene_x0", "1"}};
  }

 private:
  int dim_;
  PetscInt n_ = 900;
  PetscInt nl_ = 32;
  GasState left_{1.0, 0.0, 1.0}, right_{0.125, 0.0, 0.1};
};

}  // namespace

std::unique_ptr<Scene> MakeSod1D() { return std::make_unique<SodScene>(1); }
std::unique_ptr<Scene> MakeSod3D() { return std::make_unique<SodScene>(3); }

}  // namespace sphark
