// sphark/snapshot.hpp — particle snapshots in the SWIFT HDF5 layout (a superset of GADGET's).
//
// Layout written (SWIFT's snapshot format, swift.strw.leidenuniv.nl/docs/Snapshots; its writer
// src/common_io.c and single_io.c; GADGET-2 user guide §6.4 for the shared header):
//   /Header       BoxSize[3], Dimension[1], Time[1], Redshift[1], Scale-factor[1], Code "SWIFT"
//                 (the format), RunName, Snapshot date, NumPart_ThisFile[7] (int64),
//                 NumPart_Total[7] and NumPart_Total_HighWord[7] (uint32), TotalNumberOfParticles[7],
//                 MassTable[7], Flag_Entropy_ICs[7], NumFilesPerSnapshot[1], ThisFile[1],
//                 Virtual[1], OutputType "FullVolume", CanHaveTypes[7]; and sphark's BoxOrigin[3]
//                 (lower corner of the box) and Periodic[3] (per axis)
//   /Units, /InternalCodeUnits   the code units in cgs: "Unit mass in cgs (U_M)", ... (U_L, U_t,
//                 U_I, U_T)
//   /Cosmology    "Cosmological run" 0;  /Policy  "hydro" 1, "cosmological integration" 0, ...;
//   /RuntimePars  PeriodicBoundariesOn;  /SubgridScheme (empty);  /HydroScheme  "Adiabatic
//                 index", scheme, kernel, eta, CFL, viscosity and conduction settings
//   /PartType0    Coordinates (N x 3, double), Masses, ParticleIDs (uint64), then per-solver
//                 fields; every dataset carries SWIFT's unit attributes ("U_M exponent" ...,
//                 "a-scale exponent", "Conversion factor to CGS ...", "Expression for physical
//                 CGS units", "Description")
//   /Code         Code "sphark", Version (the program);  /Parameters  the run's settings
// Readers: this one accepts these files and the older sphark layout (scalar BoxSize with
// BoxSizeVector, scalar Time), GADGET and SWIFT files. Files are written through PETSc's HDF5
// viewer to a temporary name and renamed, so a failed write leaves nothing behind.
#pragma once

#include <petscsys.h>

#include <string>
#include <utility>
#include <vector>

#include "sphark/particles.hpp"
#include "sphark/units.hpp"

namespace sphark {

// One extra per-particle dataset in PartType0: ncomp values per particle.
struct SnapshotField {
  std::string name;         // dataset name, e.g. "Density"
  const double *data;       // ncomp * N values
  int ncomp;                // 1 for scalars, 3 for vectors
  std::string description;  // stored as the dataset's "Description" attribute
  UnitExponents units{};    // its dimensions (mass, length, time), for the unit attributes
};

// What the metadata groups record besides the particles.
struct SnapshotInfo {
  UnitSystem units;      // Units and InternalCodeUnits
  std::string run_name;  // Header/RunName
  // HydroScheme: "Adiabatic index" (when gamma > 0) and the scheme's settings.
  double gamma = 0;
  std::vector<std::pair<std::string, double>> scheme_numbers;
  std::vector<std::pair<std::string, std::string>> scheme_texts;
};

using SnapshotParameters = std::vector<std::pair<std::string, std::string>>;

// A double as parameter text that reads back to the same double (%.17g).
std::string ExactText(double x);

// Writes `parts` and `fields` to `path` (through a temporary file and a rename).
PetscErrorCode SnapshotWrite(const std::string &path, const ParticleSet &parts,
                             const std::vector<SnapshotField> &fields,
                             const SnapshotParameters &parameters,
                             const SnapshotInfo &info = SnapshotInfo());

// Writes the XDMF sidecar <path without extension>.xmf describing the snapshot at h5path
// (a Polyvertex grid of n one-node cells, heavy data referenced by absolute path), so ParaView
// opens the particles with their fields. With series set, also (re)writes the temporal
// collection <folder>/<series>.xmf that includes every <series>_NNNN.xmf of the folder up to
// this one's number, so ParaView plays the run as one time series.
PetscErrorCode XdmfWrite(const std::string &h5path, PetscInt n, double time,
                         const std::vector<SnapshotField> &fields,
                         const std::string &series = "");

// Reads the gas particles (PartType0) of a GADGET/SWIFT HDF5 file. Checks everything a solver
// relies on — the group and datasets exist, shapes agree, coordinates are finite, masses are
// positive — and says what is wrong otherwise. If the file has no Periodic attribute the box is
// taken as periodic when default_periodic is true.
PetscErrorCode SnapshotRead(const std::string &path, bool default_periodic, ParticleSet *parts);

// Reads an extra per-particle double dataset of PartType0 if present (found = false if not).
PetscErrorCode SnapshotReadField(const std::string &path, const std::string &name, int ncomp,
                                 std::vector<double> *values, bool *found);

// Errors unless `path` can be created: its folder exists and is writable. Call before long work.
PetscErrorCode CheckWritable(const std::string &path);

}  // namespace sphark
