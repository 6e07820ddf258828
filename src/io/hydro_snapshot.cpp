// Snapshots and restarts of a hydrodynamics run (see include/sphark/hydro_snapshot.hpp).
#include "sphark/hydro_snapshot.hpp"
#include "sphark/collective.hpp"

#include <cmath>
#include <cstdio>

namespace sphark {

PetscErrorCode HydroSnapshotWrite(MPI_Comm comm, const std::string &path,
                                  const HydroSnapshotView &v, const SnapshotParameters &parameters,
                                  const SnapshotInfo &info, const std::string &series) {
  PetscFunctionBeginUser;
  const UnitExponents velocity{0, 1, -1}, density{1, -3, 0}, pressure{1, -1, -2},
      length{0, 1, 0}, specific_energy{0, 2, -2};
  std::vector<SnapshotField> fields = {
      {"Velocities", v.velocity->data(), 3, "Peculiar velocities of the particles (zero-padded below 3-D)", velocity},
      {"Density", v.aux->rho.data(), 1, "SPH density of the particles", density},
      {"Pressure", v.aux->pressure.data(), 1, "Pressures of the particles (equation of state)", pressure},
      {"SmoothingLength", v.aux->h.data(), 1, "Kernel support radius h of the particles (W = 0 beyond h)", length}};
  // An isothermal gas has no energies; a rank without particles cannot tell, so ask all.
  int has_energy = !v.energy->empty();
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &has_energy, 1, MPI_INT, MPI_LOR, comm));
  if (has_energy)
    fields.push_back({"InternalEnergy", v.energy->data(), 1, "Specific internal energies of the particles", specific_energy});
  // The switches' coefficients, under SWIFT SPHENIX's names, where the run evolves them.
  const UnitExponents none{0, 0, 0};
  auto optional = [&](const std::vector<double> *values, const char *name, const char *about) -> PetscErrorCode {
    PetscFunctionBeginUser;
    int has = values && !values->empty();
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &has, 1, MPI_INT, MPI_LOR, comm));
    if (has) fields.push_back({name, values ? values->data() : nullptr, 1, about, none});
    PetscFunctionReturn(0);
  };
  PetscCall(optional(v.alpha, "ViscosityParameters", "Viscosity coefficients alpha of the particles (-sph_av_switch cullen-dehnen)"));
  PetscCall(optional(v.alpha_u, "DiffusionParameters", "Conductivity coefficients alpha_u of the particles (-sph_ac_switch sphenix)"));
  ParticleSet parts = *v.parts;
  parts.time = v.time;
  PetscCall(SnapshotWrite(comm, path, parts, fields, parameters, info));
  PetscInt64 n = parts.size();  // the sidecar describes all the file's particles
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &n, 1, MPIU_INT64, MPI_SUM, comm));
  PetscCall(OnRankZero(comm, [&]() { return XdmfWrite(path, (PetscInt)n, v.time, fields, series); }));
  PetscFunctionReturn(0);
}

PetscErrorCode HydroSnapshotWrite(const std::string &path, const HydroSnapshotView &v,
                                  const SnapshotParameters &parameters, const SnapshotInfo &info,
                                  const std::string &series) {
  return HydroSnapshotWrite(PETSC_COMM_SELF, path, v, parameters, info, series);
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
                              : o.av_switch == ViscositySwitch::kCullenDehnen
                                    ? "Monaghan (1997) signal velocity, Cullen & Dehnen (2010) switch "
                                      "(SPHENIX form) times the Balsara (1995) factor"
                                    : "Monaghan (1997) signal velocity, constant alpha"},
      {"Thermal Conductivity Model", o.ac_switch == ConductionSwitch::kSphenix
                                         ? "Price (2008) artificial conductivity, SPHENIX switch "
                                           "(Borrow et al. 2022)"
                                         : "Price (2008) artificial conductivity"}};
  info.scheme_numbers = {{"Kernel eta", eta},
                         {"CFL parameter", o.cfl},
                         {"Alpha viscosity", o.av_alpha},
                         {"Beta viscosity", o.av_beta},
                         {"Diffusion alpha", o.ac_switch == ConductionSwitch::kSphenix ? o.ac_alpha_max : o.ac_alpha},
                         {"Smoothing length tolerance", o.h_tol}};
  if (!ideal) info.scheme_numbers.push_back({"Isothermal sound speed", o.cs});
  if (o.conductivity > 0) info.scheme_numbers.push_back({"Physical conductivity", o.conductivity});
  if (o.viscosity > 0) info.scheme_numbers.push_back({"Physical kinematic viscosity", o.viscosity});
  return info;
}

namespace {

// The checks of this rank's rows of the fields of a run's initial state (agreed by the caller).
PetscErrorCode CheckInitialRows(const char *p, const HydroOptions &opts, const HydroInitialState &s,
                                RowRange rows) {
  PetscFunctionBeginUser;
  const PetscInt n = s.parts.size();
  for (size_t i = 0; i < s.velocity.size(); ++i)
    PetscCheck(std::isfinite(s.velocity[i]), PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
               "%s: particle %lld has a non-finite velocity", p,
               (long long)(rows.begin + (PetscInt64)(i / 3)));
  if (opts.eos == EquationOfState::kIdealGas)
    for (PetscInt a = 0; a < n; ++a)
      PetscCheck(std::isfinite(s.energy[a]) && s.energy[a] > 0, PETSC_COMM_SELF,
                 PETSC_ERR_FILE_UNEXPECTED,
                 "%s: particle %lld has internal energy %g; an ideal gas needs it finite and "
                 "positive (a cold gas: give a small positive value)",
                 p, (long long)(rows.begin + a), s.energy[a]);
  if (!s.density.empty())
    for (PetscInt a = 0; a < n; ++a)
      PetscCheck(std::isfinite(s.density[a]) && s.density[a] > 0, PETSC_COMM_SELF,
                 PETSC_ERR_FILE_UNEXPECTED, "%s: particle %lld has density %g; it must be positive",
                 p, (long long)(rows.begin + a), s.density[a]);
  PetscFunctionReturn(0);
}

}  // namespace

PetscErrorCode HydroInitialStateRead(MPI_Comm comm, const std::string &path,
                                     const HydroOptions &opts, RowRange rows,
                                     HydroInitialState *s) {
  PetscFunctionBeginUser;
  PetscCall(SnapshotRead(comm, path, rows, true, &s->parts));
  const char *p = path.c_str();
  PetscInt64 n;
  PetscCall(SnapshotCount(comm, path, &n));
  // A field of the file: present (when required) with one row of ncomp values per particle.
  auto read = [&](const char *name, int ncomp, bool required, const char *missing,
                  std::vector<double> *values) -> PetscErrorCode {
    PetscFunctionBeginUser;
    PetscInt64 m;
    PetscCall(SnapshotFieldRows(comm, path, name, &m));
    values->clear();
    PetscCheck(m >= 0 || !required, comm, PETSC_ERR_FILE_UNEXPECTED, "%s", missing);
    if (m < 0) PetscFunctionReturn(0);
    PetscCheck(m == n, comm, PETSC_ERR_FILE_UNEXPECTED,
               "%s: PartType0/%s has %lld values (rows); expected %lld, one per particle as in "
               "Coordinates",
               p, name, (long long)m, (long long)n);
    bool found;
    PetscCall(SnapshotReadField(comm, path, name, ncomp, rows, values, &found));
    PetscFunctionReturn(0);
  };
  char missing[PETSC_MAX_PATH_LEN + 160];
  std::snprintf(missing, sizeof(missing),
                "%s has no PartType0/Velocities, which a run starts from (write zeros for a gas "
                "at rest)",
                p);
  PetscCall(read("Velocities", 3, true, missing, &s->velocity));
  s->energy.clear();
  if (opts.eos == EquationOfState::kIdealGas) {
    std::snprintf(missing, sizeof(missing),
                  "%s has no PartType0/InternalEnergy, which an ideal gas needs (or use "
                  "-sph_eos isothermal)",
                  p);
    PetscCall(read("InternalEnergy", 1, true, missing, &s->energy));
  }
  s->density.clear();
  if (opts.density == DensityMethod::kContinuity) PetscCall(read("Density", 1, false, "", &s->density));
  PetscCall(CollectiveCheck(comm, [&]() { return CheckInitialRows(p, opts, *s, rows); }));
  PetscFunctionReturn(0);
}

PetscErrorCode HydroInitialStateRead(const std::string &path, const HydroOptions &opts,
                                     HydroInitialState *s) {
  PetscFunctionBeginUser;
  PetscInt64 n;
  PetscCall(SnapshotCount(PETSC_COMM_SELF, path, &n));
  PetscCall(HydroInitialStateRead(PETSC_COMM_SELF, path, opts, RowRange{0, n}, s));
  PetscFunctionReturn(0);
}

}  // namespace sphark
