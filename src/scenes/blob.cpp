// The "blob" test of Agertz et al. (2007, MNRAS 380, 963): a cold dense cloud in pressure
// equilibrium with a hot supersonic wind, which strips and destroys it through Kelvin-Helmholtz
// and Rayleigh-Taylor instabilities; there is no exact solution.
//   periodic box [0, 1]^(d-1) x [0, L] (-scene_length L, 3: Agertz's 10 R x 10 R x 30 R for
//   R = 0.1), the wind along the last axis (y in 2-D, z in 3-D);
//   cloud: a disc (2-D) or sphere (3-D) of radius R (-scene_r, 0.1) centred on the box's axis
//   at z_c (-scene_zc, 0.5, i.e. 5 R from the upstream edge), density chi rho_a (-scene_chi,
//   10), at rest;
//   ambient: rho_a = 1, velocity v_w = M c_a along the wind (-scene_mach M, 2.7), with
//   c_a = sqrt(gamma P / rho_a);
//   pressure P (-scene_p, 1) everywhere, so e_cloud = e_a / chi (T_cloud = T_a / chi);
//   gamma from -sph_gamma (5/3).
// Equal masses m = rho_a dx^d: the ambient on a simple cubic (square) lattice of spacing
// dx = 1 / n (-scene_n) with the cloud carved out, the cloud on a lattice of spacing
// dx / chi^(1/d) centred on it. Both lattices are symmetric under the mirror x -> 1 - x (and
// y -> 1 - y, x <-> y in 3-D) about the box's axis, so the solution keeps that symmetry to
// round-off. The cloud particles come first (indices [0, N_cloud)).
// Time unit of the test: the cloud-crushing time tau_cr = 2 R chi^(1/2) / v_w (Agertz et al.
// 2007; tau_KH ~ 1.6 tau_cr); the scene runs to 2 tau_cr.
// Diagnostics (no exact solution; printed at every snapshot):
//   cloud_frac  the retained cloud mass fraction as Agertz et al. define it: the mass of
//               gas with rho > 0.64 rho_cloud and T < 0.9 T_a (e < 0.9 e_a at fixed mu),
//               divided by the initial cloud mass N_cloud m;
//   cloud_dz    the cloud particles' (by index) centre-of-mass displacement along the wind, in R;
//   cloud_axis  the distance of their centre of mass from the box's axis, in R (0 to round-off
//               by the mirror symmetry);
//   dp_rel      |P(t) - P(0)| / |P(0)| for the total momentum P (P(0) = N_a m v_w along the
//               wind): round-off for integrators whose every stage sums pair forces
//               antisymmetrically;
//   t_tcr       t / tau_cr.
#include <algorithm>
#include <cmath>
#include <string>

#include "sphark/scene.hpp"

namespace sphark {
namespace {

class BlobScene : public Scene {
 public:
  explicit BlobScene(int dim) : dim_(dim), n_(dim == 2 ? 32 : 16) {}
  const char *name() const override { return dim_ == 2 ? "blob2d" : "blob3d"; }
  double ExpectedParticles() const override {
    const double cloud = dim_ == 2 ? M_PI * r_ * r_ : 4.0 / 3.0 * M_PI * r_ * r_ * r_;
    return (length_ + (chi_ - 1) * cloud) * std::pow((double)n_, dim_);
  }
  double WindSpeed(double gamma) const { return mach_ * std::sqrt(gamma * p_ / rho_a_); }
  // tau_cr = 2 R chi^(1/2) / v_w, with the wind speed of the run's gamma.
  double CrushingTime() const { return 2 * r_ * std::sqrt(chi_) / WindSpeed(gamma_); }
  double EndTime() const override { return 2 * CrushingTime(); }

  PetscErrorCode SetFromOptions() override {
    PetscFunctionBeginUser;
    PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Blob test scene (Agertz et al. 2007)", "scene");
    PetscCall(PetscOptionsInt("-scene_n", "Ambient lattice particles per unit length", "", n_, &n_, nullptr));
    PetscCall(PetscOptionsReal("-scene_r", "Cloud radius R", "", r_, &r_, nullptr));
    PetscCall(PetscOptionsReal("-scene_length", "Box length L along the wind (a multiple of 1/n)", "", length_, &length_, nullptr));
    PetscCall(PetscOptionsReal("-scene_zc", "Cloud centre along the wind", "", zc_, &zc_, nullptr));
    PetscCall(PetscOptionsReal("-scene_chi", "Density contrast rho_cloud / rho_ambient", "", chi_, &chi_, nullptr));
    PetscCall(PetscOptionsReal("-scene_mach", "Wind Mach number in the ambient gas", "", mach_, &mach_, nullptr));
    PetscCall(PetscOptionsReal("-scene_p", "Pressure (cloud and ambient)", "", p_, &p_, nullptr));
    PetscOptionsEnd();
    PetscCheck(n_ >= 8, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "-scene_n %" PetscInt_FMT " must be at least 8", n_);
    PetscCheck(chi_ >= 1 && p_ > 0 && mach_ >= 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "blob: -scene_chi must be at least 1, -scene_p positive, -scene_mach not negative");
    PetscCheck(r_ > 0 && r_ < 0.5 && zc_ - r_ > 0 && zc_ + r_ < length_, PETSC_COMM_WORLD,
               PETSC_ERR_ARG_OUTOFRANGE,
               "blob: the cloud (-scene_r %g at -scene_zc %g) must lie inside the box "
               "(width 1, -scene_length %g)", r_, zc_, length_);
    const double nz = length_ * n_;
    PetscCheck(std::fabs(nz - std::round(nz)) < 1e-9 * nz, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "blob: -scene_length %g must be a multiple of 1/-scene_n = %g", length_, 1.0 / n_);
    centre_[0] = 0.5, centre_[1] = dim_ == 2 ? zc_ : 0.5, centre_[2] = dim_ == 3 ? zc_ : 0.0;
    PetscFunctionReturn(0);
  }

  PetscErrorCode SetPhysics(const HydroOptions &opts) override {
    PetscFunctionBeginUser;
    PetscCheck(opts.eos == EquationOfState::kIdealGas, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
               "blob: the cloud is told apart by its temperature: it needs -sph_eos ideal");
    gamma_ = opts.gamma;
    PetscFunctionReturn(0);
  }

  // The particle positions, cloud first; sets n_cloud_, n_total_ and mass_.
  std::vector<double> Positions() {
    const double dx = 1.0 / n_, dxc = dx / std::pow(chi_, 1.0 / dim_);
    const double *c = centre_;
    auto inside = [&](const double *x) {
      double r2 = 0;
      for (int k = 0; k < dim_; ++k) r2 += (x[k] - c[k]) * (x[k] - c[k]);
      return r2 < r_ * r_;
    };
    std::vector<double> x;
    // The cloud: a lattice of spacing dxc with points at c + (i + 1/2) dxc, i in [-K, K).
    const PetscInt kc = (PetscInt)std::ceil(r_ / dxc) + 1;
    for (PetscInt i = -kc; i < kc; ++i)
      for (PetscInt j = -kc; j < kc; ++j)
        for (PetscInt l = (dim_ == 3 ? -kc : 0); l < (dim_ == 3 ? kc : 1); ++l) {
          const double q[3] = {c[0] + (i + 0.5) * dxc, c[1] + (j + 0.5) * dxc,
                               dim_ == 3 ? c[2] + (l + 0.5) * dxc : 0.0};
          if (inside(q)) x.insert(x.end(), q, q + 3);
        }
    n_cloud_ = (PetscInt)(x.size() / 3);
    // The ambient: the lattice of spacing dx outside the cloud.
    const PetscInt nw = (PetscInt)std::lround(length_ * n_);
    const PetscInt n1 = dim_ == 2 ? nw : n_, n2 = dim_ == 3 ? nw : 1;
    for (PetscInt i = 0; i < n_; ++i)
      for (PetscInt j = 0; j < n1; ++j)
        for (PetscInt l = 0; l < n2; ++l) {
          const double q[3] = {(i + 0.5) * dx, (j + 0.5) * dx, dim_ == 3 ? (l + 0.5) * dx : 0.0};
          if (!inside(q)) x.insert(x.end(), q, q + 3);
        }
    n_total_ = (PetscInt)(x.size() / 3);
    mass_ = std::pow(dx, dim_) * rho_a_;
    return x;
  }

  PetscErrorCode Initialise(const HydroOptions &opts, HydroInitialState *s) override {
    PetscFunctionBeginUser;
    gamma_ = opts.gamma;
    const int w = dim_ - 1;  // the wind's axis
    ParticleSet &p = s->parts;
    p.box.dim = dim_;
    for (int k = 0; k < 3; ++k) {
      p.box.lo[k] = 0;
      p.box.len[k] = k < w ? 1 : (k == w ? length_ : 0);
      p.box.periodic[k] = k < dim_;
    }
    std::vector<double> x = Positions();
    const PetscInt n = n_total_;
    p.resize(n);
    p.x = x;
    s->velocity.assign(3 * (size_t)n, 0.0);
    s->energy.resize(n);
    s->density.clear();
    const double ea = p_ / ((gamma_ - 1) * rho_a_), vw = WindSpeed(gamma_);
    for (PetscInt a = 0; a < n; ++a) {
      p.mass[a] = mass_;
      const bool cloud = a < n_cloud_;
      s->energy[a] = cloud ? ea / chi_ : ea;
      if (!cloud) s->velocity[3 * (size_t)a + w] = vw;
    }
    PetscFunctionReturn(0);
  }

  PetscErrorCode Errors(const HydroOptions &opts, const HydroSnapshotView &v,
                        std::vector<std::pair<std::string, double>> *errors) override {
    PetscFunctionBeginUser;
    gamma_ = opts.gamma;
    const int w = dim_ - 1;
    const Box &box = v.parts->box;
    const PetscInt n = v.parts->size();
    if (n_total_ == 0) (void)Positions();  // a run resumed from a snapshot: the counts
    PetscCheck(n_cloud_ > 0 && n == n_total_, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
               "blob: the diagnostics need the particles the scene made (%" PetscInt_FMT
               " of them, %" PetscInt_FMT " in the cloud), got %" PetscInt_FMT,
               n_total_, n_cloud_, n);
    const double rho_c = chi_ * rho_a_, ea = p_ / ((gamma_ - 1) * rho_a_);
    double retained = 0, mom[3] = {0, 0, 0}, cm[3] = {0, 0, 0}, mc = 0;
    const double *c = centre_;
    for (PetscInt a = 0; a < n; ++a) {
      const double m = v.parts->mass[a];
      for (int k = 0; k < 3; ++k) mom[k] += m * (*v.velocity)[3 * (size_t)a + k];
      if (v.aux->rho[a] > 0.64 * rho_c && (*v.energy)[a] < 0.9 * ea) retained += m;
      if (a < n_cloud_) {
        const double *xa = &v.parts->x[3 * (size_t)a];
        for (int k = 0; k < dim_; ++k) cm[k] += m * box.delta(k, xa[k], c[k]);
        mc += m;
      }
    }
    double axis2 = 0;
    for (int k = 0; k < w; ++k) axis2 += (cm[k] / mc) * (cm[k] / mc);
    const double p0 = (double)(n_total_ - n_cloud_) * mass_ * WindSpeed(gamma_);
    double dp2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = mom[k] - (k == w ? p0 : 0.0);
      dp2 += d * d;
    }
    *errors = {{"cloud_frac", retained / (n_cloud_ * mass_)},
               {"cloud_dz", cm[w] / mc / r_},
               {"cloud_axis", std::sqrt(axis2) / r_},
               {"dp_rel", std::sqrt(dp2) / p0},
               {"t_tcr", v.time / CrushingTime()}};
    PetscFunctionReturn(0);
  }

  SnapshotParameters Parameters() const override {
    return {{"scene", name()},
            {"scene_n", std::to_string(n_)},
            {"scene_r", std::to_string(r_)},
            {"scene_length", std::to_string(length_)},
            {"scene_zc", std::to_string(zc_)},
            {"scene_chi", std::to_string(chi_)},
            {"scene_mach", std::to_string(mach_)},
            {"scene_p", std::to_string(p_)},
            {"scene_n_cloud", std::to_string(n_cloud_)},
            {"scene_tau_cr", std::to_string(CrushingTime())}};
  }

 private:
  int dim_;
  PetscInt n_;
  double r_ = 0.1, length_ = 3, zc_ = 0.5, chi_ = 10, mach_ = 2.7, p_ = 1, rho_a_ = 1;
  double gamma_ = 5.0 / 3.0, mass_ = 0, centre_[3] = {0.5, 0.5, 0.5};
  PetscInt n_cloud_ = 0, n_total_ = 0;
};

}  // namespace

std::unique_ptr<Scene> MakeBlob2D() { return std::make_unique<BlobScene>(2); }
std::unique_ptr<Scene> MakeBlob3D() { return std::make_unique<BlobScene>(3); }

}  // namespace sphark
