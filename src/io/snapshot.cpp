// Snapshot files in the GADGET/SWIFT HDF5 layout (see include/sphark/snapshot.hpp).
//
// Written with the HDF5 C library that PETSc itself links; every HDF5 call is checked and
// turned into a PETSc error that names the file and the object. Writes go to
// "<path>.tmp.<pid>" and are renamed into place only when complete.
#include "sphark/snapshot.hpp"
#include "sphark/particle_checks.hpp"
#include "sphark/version.hpp"

#include <hdf5.h>
#include <petscviewerhdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "io/h5_util.hpp"
#include "io/swift_metadata.hpp"

namespace sphark {
namespace {

using io::H5Handle;
using io::SilenceHdf5;

PetscErrorCode WriteDataset(hid_t group, const char *name, hid_t type, hsize_t n, int ncomp,
                            const void *data, const std::string &description,
                            const UnitExponents &dims, const UnitSystem &units,
                            const char *path) {
  PetscFunctionBeginUser;
  hsize_t shape[2] = {n, (hsize_t)ncomp};
  H5Handle space(H5Screate_simple(ncomp == 1 ? 1 : 2, shape, nullptr), H5Sclose);
  H5Handle dset(H5Dcreate2(group, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                H5Dclose);
  SPHARK_CHECK_H5(dset.get(), "Cannot create dataset %s in %s", name, path);
  if (n > 0)
    SPHARK_CHECK_H5(H5Dwrite(dset.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
                    "Cannot write dataset %s in %s (disk full?)", name, path);
  PetscCall(io::WriteUnitAttributes(dset.get(), path, dims, units));
  PetscCall(io::WriteStringAttribute(dset.get(), "Description",
                                     description.empty() ? name : description, path));
  PetscFunctionReturn(0);
}

// Writes the whole snapshot into the open HDF5 file `fid` (named `path`, the temporary name).
PetscErrorCode WriteFile(hid_t fid, const char *path, const ParticleSet &parts,
                         const std::vector<SnapshotField> &fields,
                         const SnapshotParameters &parameters, const SnapshotInfo &info) {
  PetscFunctionBeginUser;
  const PetscInt n = parts.size();
  PetscCall(io::WriteSwiftHeader(fid, path, parts, info));
  PetscCall(io::WriteSwiftGroups(fid, path, parts, info));
  // Code and Parameters: provenance, so a plot script can label itself.
  {
    H5Handle code, par;
    PetscCall(io::CreateGroup(fid, "Code", path, &code));
    PetscCall(io::WriteStringAttribute(code.get(), "Code", "sphark", path));
    PetscCall(io::WriteStringAttribute(code.get(), "Version", SPHARK_VERSION, path));
    PetscCall(io::CreateGroup(fid, "Parameters", path, &par));
    for (const auto &[key, value] : parameters)
      PetscCall(io::WriteStringAttribute(par.get(), key.c_str(), value, path));
  }
  // PartType0: the particles and the solver's fields.
  {
    H5Handle gas;
    PetscCall(io::CreateGroup(fid, "PartType0", path, &gas));
    const hid_t g = gas.get();
    const UnitSystem &u = info.units;
    PetscCall(WriteDataset(g, "Coordinates", H5T_NATIVE_DOUBLE, n, 3, parts.x.data(),
                           "Co-moving position of the particles (zero-padded below 3-D)",
                           {0, 1, 0}, u, path));
    PetscCall(WriteDataset(g, "Masses", H5T_NATIVE_DOUBLE, n, 1, parts.mass.data(),
                           "Masses of the particles", {1, 0, 0}, u, path));
    std::vector<unsigned long long> ids(parts.id.begin(), parts.id.end());
    PetscCall(WriteDataset(g, "ParticleIDs", H5T_NATIVE_ULLONG, n, 1, ids.data(),
                           "Unique ID of the particles", {0, 0, 0}, u, path));
    for (const SnapshotField &f : fields)
      PetscCall(WriteDataset(g, f.name.c_str(), H5T_NATIVE_DOUBLE, n, f.ncomp, f.data,
                             f.description, f.units, u, path));
  }
  SPHARK_CHECK_H5(H5Fflush(fid, H5F_SCOPE_GLOBAL), "Cannot flush %s (disk full?)", path);
  PetscFunctionReturn(0);
}

// Creates `path` through PETSc's HDF5 viewer and writes the snapshot into it.
PetscErrorCode WriteThroughViewer(const char *path, const ParticleSet &parts,
                                  const std::vector<SnapshotField> &fields,
                                  const SnapshotParameters &parameters,
                                  const SnapshotInfo &info) {
  PetscFunctionBeginUser;
  PetscViewer viewer;
  PetscCall(PetscViewerHDF5Open(PETSC_COMM_SELF, path, FILE_MODE_WRITE, &viewer));
  hid_t fid;
  PetscErrorCode ierr = PetscViewerHDF5GetFileId(viewer, &fid);
  if (!ierr) ierr = WriteFile(fid, path, parts, fields, parameters, info);
  PetscCall(PetscViewerDestroy(&viewer));
  PetscCall(ierr);
  PetscFunctionReturn(0);
}

// Reads a numeric attribute of up to `max` values; returns the count read (0 if absent).
int ReadAttribute(hid_t obj, const char *name, hid_t memtype, void *out, int max) {
  if (H5Aexists(obj, name) <= 0) return 0;
  H5Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!attr.ok()) return 0;
  H5Handle space(H5Aget_space(attr.get()), H5Sclose);
  const hssize_t npoints = H5Sget_simple_extent_npoints(space.get());
  if (npoints < 1 || npoints > max) return 0;
  if (H5Aread(attr.get(), memtype, out) < 0) return 0;
  return (int)npoints;
}

// Opens a dataset of PartType0 and returns its shape (rank and dims).
PetscErrorCode OpenDataset(hid_t gas, const char *name, const char *path, H5Handle *dset,
                           int *rank, hsize_t dims[2]) {
  PetscFunctionBeginUser;
  *dset = H5Handle(H5Dopen2(gas, name, H5P_DEFAULT), H5Dclose);
  if (!dset->ok())
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s: cannot open dataset PartType0/%s",
            path, name);
  H5Handle space(H5Dget_space(dset->get()), H5Sclose);
  *rank = H5Sget_simple_extent_ndims(space.get());
  if (*rank < 1 || *rank > 2)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
            "%s: PartType0/%s has rank %d; expected 1 or 2", path, name, *rank);
  dims[1] = 1;
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  H5Handle type(H5Dget_type(dset->get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
            "%s: PartType0/%s holds %s, not numbers; write it as floating-point (or integer) "
            "values",
            path, name, cls == H5T_STRING ? "strings" : "a non-numeric type");
  PetscFunctionReturn(0);
}

// Before a dataset of n x ncol values is read: n fits this build's counts, and the values fit in
// memory (a damaged header can claim any size).
PetscErrorCode CheckDatasetSize(const char *path, const char *name, hsize_t n, hsize_t ncol) {
  PetscFunctionBeginUser;
  if (n > (hsize_t)PETSC_MAX_INT)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
            "%s: PartType0/%s has %llu rows, more than this build's 32-bit counts allow (%d): "
            "the file is damaged, or needs a 64-bit-index build",
            path, name, (unsigned long long)n, (int)PETSC_MAX_INT);
  char what[256];
  std::snprintf(what, sizeof(what), "%s: PartType0/%s", path, name);
  PetscCall(CheckMemory(16.0 * (double)n * (double)ncol, (PetscInt64)n, what));
  PetscFunctionReturn(0);
}

PetscErrorCode OpenForReading(const std::string &path, H5Handle *file) {
  PetscFunctionBeginUser;
  SilenceHdf5();
  std::error_code ec;
  if (path.empty())
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "The input file name is empty: give -i FILE");
  if (!std::filesystem::exists(path, ec))
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Input file %s does not exist", path.c_str());
  if (std::filesystem::is_directory(path, ec))
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Input %s is a folder; give an HDF5 file",
            path.c_str());
  if (access(path.c_str(), R_OK) != 0)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Input file %s is not readable (permissions)",
            path.c_str());
  if (H5Fis_hdf5(path.c_str()) <= 0)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
            "Input file %s is not an HDF5 file (expected a GADGET/SWIFT HDF5 snapshot)",
            path.c_str());
  *file = H5Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file->ok())
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_READ,
            "Input file %s is damaged: it starts as HDF5 but cannot be opened (truncated by an "
            "interrupted write or copy?)",
            path.c_str());
  PetscFunctionReturn(0);
}

}  // namespace

std::string ExactText(double x) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", x);
  return buf;
}

PetscErrorCode CheckWritable(const std::string &path) {
  PetscFunctionBeginUser;
  namespace fs = std::filesystem;
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN,
            "Output folder %s does not exist: create it or choose another -o", dir.c_str());
  if (access(dir.c_str(), W_OK) != 0)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN,
            "Output folder %s is not writable: choose another -o", dir.c_str());
  if (fs::is_directory(path, ec))
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Output %s is a folder; give a file name",
            path.c_str());
  PetscFunctionReturn(0);
}

PetscErrorCode SnapshotWrite(const std::string &path, const ParticleSet &parts,
                             const std::vector<SnapshotField> &fields,
                             const SnapshotParameters &parameters, const SnapshotInfo &info) {
  PetscFunctionBeginUser;
  SilenceHdf5();
  PetscCall(CheckWritable(path));
  const std::string tmp = path + ".tmp." + std::to_string((long)getpid());
  // Write the temporary file; on any failure remove it and pass the error on.
  PetscErrorCode ierr = WriteThroughViewer(tmp.c_str(), parts, fields, parameters, info);
  if (ierr) {
    std::remove(tmp.c_str());
    PetscCall(ierr);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "Cannot rename %s to %s: %s", tmp.c_str(),
            path.c_str(), std::strerror(err));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode SnapshotRead(const std::string &path, bool default_periodic, ParticleSet *parts) {
  PetscFunctionBeginUser;
  const char *p = path.c_str();
  H5Handle file;
  PetscCall(OpenForReading(path, &file));
  if (H5Lexists(file.get(), "PartType0", H5P_DEFAULT) <= 0)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
            "%s has no group PartType0 (gas particles); is it a GADGET/SWIFT snapshot?", p);
  H5Handle gas(H5Gopen2(file.get(), "PartType0", H5P_DEFAULT), H5Gclose);
  if (!gas.ok())
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s: PartType0 is not a group", p);

  // Header: dimension, box, periodicity, the mass table (all optional but BoxSize).
  int dim = 3, periodic[3] = {default_periodic, default_periodic, default_periodic};
  double boxvec[3] = {0, 0, 0}, lo[3] = {0, 0, 0}, masstable[6] = {0, 0, 0, 0, 0, 0};
  double time = 0;
  long long header_count = -1;
  bool have_box = false;
  if (H5Lexists(file.get(), "Header", H5P_DEFAULT) > 0) {
    H5Handle header(H5Gopen2(file.get(), "Header", H5P_DEFAULT), H5Gclose);
    const hid_t h = header.get();
    ReadAttribute(h, "Dimension", H5T_NATIVE_INT, &dim, 1);
    double bs[3];
    const int nbs = ReadAttribute(h, "BoxSize", H5T_NATIVE_DOUBLE, bs, 3);
    if (nbs == 1) boxvec[0] = boxvec[1] = boxvec[2] = bs[0];
    if (nbs == 3) std::copy(bs, bs + 3, boxvec);
    if (ReadAttribute(h, "BoxSizeVector", H5T_NATIVE_DOUBLE, bs, 3) == 3)
      std::copy(bs, bs + 3, boxvec);
    have_box = nbs > 0;
    ReadAttribute(h, "BoxOrigin", H5T_NATIVE_DOUBLE, lo, 3);
    ReadAttribute(h, "Periodic", H5T_NATIVE_INT, periodic, 3);
    ReadAttribute(h, "MassTable", H5T_NATIVE_DOUBLE, masstable, 6);
    ReadAttribute(h, "Time", H5T_NATIVE_DOUBLE, &time, 1);
    // The particle count, when the header gives it (scalar or array of 6 or 7, with HighWord).
    unsigned long long count[7] = {0}, high[7] = {0};
    const int ncount = ReadAttribute(h, "NumPart_ThisFile", H5T_NATIVE_ULLONG, count, 7);
    ReadAttribute(h, "NumPart_Total_HighWord", H5T_NATIVE_ULLONG, high, 7);
    header_count = ncount > 0 ? (long long)(count[0] + (high[0] << 32)) : -1;
  }
  if (!std::isfinite(time))
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
            "%s: Header/Time is %g; it must be a finite number", p, time);
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(boxvec[k]) || !std::isfinite(lo[k]))
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
              "%s: Header/BoxSize or BoxOrigin is not finite (axis %d)", p, k);
  if (dim < 1 || dim > 3)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s: Header/Dimension is %d; expected 1-3",
            p, dim);

  // Coordinates: N x 3 (GADGET/SWIFT), or N x dim.
  H5Handle dset;
  int rank;
  hsize_t dims[2];
  if (H5Lexists(gas.get(), "Coordinates", H5P_DEFAULT) <= 0)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s has no dataset PartType0/Coordinates",
            p);
  PetscCall(OpenDataset(gas.get(), "Coordinates", p, &dset, &rank, dims));
  const hsize_t n = dims[0], ncol = rank == 2 ? dims[1] : 1;
  if (n < 1)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s: PartType0/Coordinates is empty", p);
  if (!(ncol == 3 || (int)ncol == dim) || (rank == 1 && dim != 1))
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
            "%s: PartType0/Coordinates has shape %llu x %llu; expected N x 3 (or N x %d)", p,
            (unsigned long long)n, (unsigned long long)ncol, dim);
  if (header_count >= 0 && (hsize_t)header_count != n)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
            "%s: Header/NumPart_ThisFile says %lld gas particles but PartType0/Coordinates has "
            "%llu: the file is inconsistent",
            p, header_count, (unsigned long long)n);
  PetscCall(CheckDatasetSize(p, "Coordinates", n, ncol));
  std::vector<double> raw(n * ncol);
  if (H5Dread(dset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_READ, "%s: cannot read PartType0/Coordinates", p);
  parts->resize((PetscInt)n);
  for (hsize_t i = 0; i < n; ++i)
    for (hsize_t k = 0; k < ncol && k < 3; ++k) parts->x[3 * i + k] = raw[i * ncol + k];
  for (hsize_t i = 0; i < n; ++i)
    for (int k = 0; k < dim; ++k)
      if (!std::isfinite(parts->x[3 * i + k]))
        SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
                "%s: particle %llu has a non-finite coordinate (%g)", p, (unsigned long long)i,
                parts->x[3 * i + k]);

  // Masses: the dataset, or MassTable[0] for all particles (GADGET convention).
  if (H5Lexists(gas.get(), "Masses", H5P_DEFAULT) > 0) {
    PetscCall(OpenDataset(gas.get(), "Masses", p, &dset, &rank, dims));
    if (rank != 1 || dims[0] != n)
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
              "%s: PartType0/Masses has %llu x %llu values; expected %llu (one per particle)", p,
              (unsigned long long)dims[0], (unsigned long long)(rank == 2 ? dims[1] : 1),
              (unsigned long long)n);
    if (H5Dread(dset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, parts->mass.data()) <
        0)
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_READ, "%s: cannot read PartType0/Masses", p);
  } else if (masstable[0] > 0) {
    std::fill(parts->mass.begin(), parts->mass.end(), masstable[0]);
  } else {
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
            "%s has neither PartType0/Masses nor a positive Header/MassTable[0]", p);
  }
  for (hsize_t i = 0; i < n; ++i)
    if (!(parts->mass[i] > 0) || !std::isfinite(parts->mass[i]))
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
              "%s: particle %llu has mass %g; masses must be positive and finite", p,
              (unsigned long long)i, parts->mass[i]);

  // ParticleIDs: optional; 1..N when absent.
  if (H5Lexists(gas.get(), "ParticleIDs", H5P_DEFAULT) > 0) {
    PetscCall(OpenDataset(gas.get(), "ParticleIDs", p, &dset, &rank, dims));
    if (rank != 1 || dims[0] != n)
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
              "%s: PartType0/ParticleIDs has %llu values; expected %llu", p,
              (unsigned long long)dims[0], (unsigned long long)n);
    if (H5Dread(dset.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, parts->id.data()) < 0)
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_READ, "%s: cannot read PartType0/ParticleIDs", p);
  }

  // Box: periodic axes need a positive size; open axes default to the particles' extent.
  Box &box = parts->box;
  box.dim = dim;
  for (int k = 0; k < 3; ++k) {
    box.periodic[k] = k < dim && periodic[k];
    box.lo[k] = lo[k];
    box.len[k] = boxvec[k];
  }
  for (int k = 0; k < dim; ++k) {
    if (box.periodic[k] && !(box.len[k] > 0))
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
              "%s: axis %d is periodic but Header/BoxSize is %s; give a positive BoxSize or "
              "mark the box open",
              p, k, have_box ? "not positive" : "missing");
    if (box.periodic[k]) {  // the particles must lie in the periodic box, or it wraps them
      const double tol = 1e-9 * box.len[k];
      for (hsize_t i = 0; i < n; ++i) {
        const double x = parts->x[3 * i + k];
        if (x < box.lo[k] - tol || x > box.lo[k] + box.len[k] + tol)
          SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
                  "%s: particle %llu lies at %.9g on axis %d, outside the periodic box [%g, %g): "
                  "the BoxSize is smaller than the particles' extent; give the right "
                  "Header/BoxSize (and BoxOrigin), or mark the box open (Header/Periodic 0)",
                  p, (unsigned long long)i, x, k, box.lo[k], box.lo[k] + box.len[k]);
      }
    }
    if (!box.periodic[k] && !(box.len[k] > 0)) {
      double mn = parts->x[k], mx = parts->x[k];
      for (hsize_t i = 0; i < n; ++i) {
        mn = std::min(mn, parts->x[3 * i + k]);
        mx = std::max(mx, parts->x[3 * i + k]);
      }
      box.lo[k] = mn;
      box.len[k] = std::max(mx - mn, 1e-300);
    }
  }
  parts->time = time;
  PetscFunctionReturn(0);
}

PetscErrorCode SnapshotReadField(const std::string &path, const std::string &name, int ncomp,
                                 std::vector<double> *values, bool *found) {
  PetscFunctionBeginUser;
  const char *p = path.c_str();
  H5Handle file;
  PetscCall(OpenForReading(path, &file));
  *found = false;
  if (H5Lexists(file.get(), "PartType0", H5P_DEFAULT) <= 0) PetscFunctionReturn(0);
  H5Handle gas(H5Gopen2(file.get(), "PartType0", H5P_DEFAULT), H5Gclose);
  if (H5Lexists(gas.get(), name.c_str(), H5P_DEFAULT) <= 0) PetscFunctionReturn(0);
  H5Handle dset;
  int rank;
  hsize_t dims[2];
  PetscCall(OpenDataset(gas.get(), name.c_str(), p, &dset, &rank, dims));
  const hsize_t ncol = rank == 2 ? dims[1] : 1;
  if ((int)ncol != ncomp)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
            "%s: PartType0/%s has %llu components per particle; expected %d", p, name.c_str(),
            (unsigned long long)ncol, ncomp);
  PetscCall(CheckDatasetSize(p, name.c_str(), dims[0], ncol));
  values->resize(dims[0] * ncol);
  if (H5Dread(dset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values->data()) < 0)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_READ, "%s: cannot read PartType0/%s", p,
            name.c_str());
  *found = true;
  PetscFunctionReturn(0);
}

}  // namespace sphark
