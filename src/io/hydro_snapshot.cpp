// Snapshots and restarts of a hydrodynamics run (see include/sphark/hydro_snapshot.hpp).
#include "sphark/hydro_snapshot.hpp"

#include <cmath>

namespace sphark {

PetscErrorCode HydroSnapshotWrite(const std::string &path, const HydroSnapshotView &v,
                                  const SnapshotParameters &parameters, const SnapshotInfo &info,
                                  const std::string &series) {
  PetscFunctionBeginUser;
  const UnitExponents velocity{0, 1, -1}, density{1, -3, 0}, pressure{1, -1, -2},
      length{0, 1, 0}, specific_energy{0, 2, -2};
  std::vector<SnapshotField> fields = {
      {"Velocities", v.velocity->data(), 3, "Peculiar velocities of the particles (zero-padded below 3-D)", velocity},
      {"Density", v.aux->rho.data(), 1, "SPH density of the particles", density},
      {"Pressure", v.aux->pressure.data(), 1, "Pressures of the particles (equation of state)", pressure},
      {"SmoothingLength", v.aux->h.data(), 1, "Kernel support radius h of the particles (W = 0 beyond h)", length}};
  if (!v.energy->empty())
    fields.push_back({"InternalEnergy", v.energy->data(), 1, "Specific internal energies of the particles", specific_energy});
  ParticleSet parts = *v.parts;
  parts.time = v.time;
  PetscCall(SnapshotWrite(path, parts, fields, parameters, info));
  PetscCall(XdmfWrite(path, parts.size(), v.time, fields, series));
  PetscFunctionReturn(0);
}

SnapshotInfo HydroSnapshotInfo(const HydroOptions &o, double eta, const UnitSystem &units,
                               const std::string &run_name) {
  SnapshotInfo info;
  info.units = units;
  info.run_name = run_name;
  const bool ideal = o.eos == EquationOfState::kIdealGas;
  info.gamma = ideal ? o.gamma : 1.0;
  info.scheme_texts = {
      {"Scheme", o.density == DensityMethod::kSummation
                     ? "sphark grad-h SPH, density by summation (Price 2012)"
                     : "sphark SPH, density by the continuity equation"},
      {"Kernel function", o.kernel},
      {"Equation of state", ideal ? "ideal gas" : "isothermal"},
      {"Viscosity Model", o.av_switch == ViscositySwitch::kBalsara
                              ? "Monaghan (1997) signal velocity, Balsara (1995) switch"
                              : "Monaghan (1997) signal velocity, constant alpha"},
      {"Thermal Conductivity Model", "Price (2008) artificial conductivity"}};
  info.scheme_numbers = {{"Kernel eta", eta},
                         {"CFL parameter", o.cfl},
                         {"Alpha viscosity", o.av_alpha},
                         {"Beta viscosity", o.av_beta},
                         {"Diffusion alpha", o.ac_alpha},
                         {"Smoothing length tolerance", o.h_tol}};
  if (!ideal) info.scheme_numbers.push_back({"Isothermal sound speed", o.cs});
  if (o.conductivity > 0) info.scheme_numbers.push_back({"Physical conductivity", o.conductivity});
  if (o.viscosity > 0) info.scheme_numbers.push_back({"Physical kinematic viscosity", o.viscosity});
  return info;
}

PetscErrorCode HydroInitialStateRead(const std::string &path, const HydroOptions &opts,
                                     HydroInitialState *s) {
  PetscFunctionBeginUser;
  PetscCall(SnapshotRead(path, true, &s->parts));
  const PetscInt n = s->parts.size();
  const char *p = path.c_str();
  bool found;
  PetscCall(SnapshotReadField(path, "Velocities", 3, &s->velocity, &found));
  PetscCheck(found, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "%s has no PartType0/Velocities, which a run starts from (write zeros for a gas at "
             "rest)",
             p);
  PetscCheck((PetscInt)s->velocity.size() == 3 * n, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "%s: PartType0/Velocities has %zu values; expected %" PetscInt_FMT " x 3", p,
             s->velocity.size(), n);
  for (size_t i = 0; i < s->velocity.size(); ++i)
    PetscCheck(std::isfinite(s->velocity[i]), PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
               "%s: particle %zu has a non-finite velocity", p, i / 3);
  s->energy.clear();
  if (opts.eos == EquationOfState::kIdealGas) {
    PetscCall(SnapshotReadField(path, "InternalEnergy", 1, &s->energy, &found));
    PetscCheck(found, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
               "%s has no PartType0/InternalEnergy, which an ideal gas needs (or use "
               "-sph_eos isothermal)",
               p);
    PetscCheck((PetscInt)s->energy.size() == n, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
               "%s: PartType0/InternalEnergy has %zu values; expected %" PetscInt_FMT, p,
               s->energy.size(), n);
    for (PetscInt a = 0; a < n; ++a)
      PetscCheck(std::isfinite(s->energy[a]) && s->energy[a] > 0, PETSC_COMM_SELF,
                 PETSC_ERR_FILE_UNEXPECTED,
                 "%s: particle %" PetscInt_FMT " has internal energy %g; an ideal gas needs it "
                 "finite and positive (a cold gas: give a small positive value)",
                 p, a, s->energy[a]);
  }
  s->density.clear();
  if (opts.density == DensityMethod::kContinuity) {
    PetscCall(SnapshotReadField(path, "Density", 1, &s->density, &found));
    PetscCheck(!found || (PetscInt)s->density.size() == n, PETSC_COMM_SELF,
               PETSC_ERR_FILE_UNEXPECTED,
               "%s: PartType0/Density has %zu values; expected %" PetscInt_FMT " (one per particle)",
               p, s->density.size(), n);
    if (found)
      for (PetscInt a = 0; a < n; ++a)
        PetscCheck(std::isfinite(s->density[a]) && s->density[a] > 0, PETSC_COMM_SELF,
                   PETSC_ERR_FILE_UNEXPECTED,
                   "%s: particle %" PetscInt_FMT " has density %g; it must be positive", p, a,
                   s->density[a]);
  }
  PetscFunctionReturn(0);
}

}  // namespace sphark
