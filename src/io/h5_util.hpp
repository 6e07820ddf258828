// io/h5_util.hpp — small helpers over the HDF5 C library for the snapshot writer and reader:
// an owning handle, and attribute writes in the forms SWIFT uses (numeric arrays, 1-element
// arrays for scalars, fixed-length strings). Every failure is a PETSc error naming the file.
#pragma once

#include <hdf5.h>
#include <petscsys.h>

#include <string>

namespace sphark::io {

// Owns one HDF5 identifier and closes it with the matching H5?close.
class H5Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  H5Handle() = default;
  H5Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  H5Handle(const H5Handle &) = delete;
  H5Handle &operator=(const H5Handle &) = delete;
  H5Handle(H5Handle &&o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  H5Handle &operator=(H5Handle &&o) noexcept {
    reset();
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
    return *this;
  }
  ~H5Handle() { reset(); }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

// HDF5 prints its own error stack by default; sphark reports errors itself.
inline void SilenceHdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

#define SPHARK_CHECK_H5(expr, ...)                                                 \
  do {                                                                             \
    if ((expr) < 0) SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, __VA_ARGS__);   \
  } while (0)

// An attribute of n values of `type` (n = 0: a scalar dataspace; SWIFT writes even single
// values as 1-element arrays, so pass n = 1 for those).
inline PetscErrorCode WriteAttribute(hid_t obj, const char *name, hid_t type, hsize_t n,
                                     const void *value, const char *path) {
  PetscFunctionBeginUser;
  H5Handle space(n == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr), H5Sclose);
  H5Handle attr(H5Acreate2(obj, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  SPHARK_CHECK_H5(attr.get(), "Cannot create attribute %s in %s", name, path);
  SPHARK_CHECK_H5(H5Awrite(attr.get(), type, value), "Cannot write attribute %s in %s", name, path);
  PetscFunctionReturn(0);
}

inline PetscErrorCode WriteDouble(hid_t obj, const char *name, double value, const char *path) {
  return WriteAttribute(obj, name, H5T_NATIVE_DOUBLE, 1, &value, path);
}
inline PetscErrorCode WriteFloat(hid_t obj, const char *name, float value, const char *path) {
  return WriteAttribute(obj, name, H5T_NATIVE_FLOAT, 1, &value, path);
}
inline PetscErrorCode WriteInt(hid_t obj, const char *name, int value, const char *path) {
  return WriteAttribute(obj, name, H5T_NATIVE_INT, 1, &value, path);
}

// A fixed-length string attribute (read by h5py as bytes, as SWIFT's are).
inline PetscErrorCode WriteStringAttribute(hid_t obj, const char *name, const std::string &value,
                                           const char *path) {
  PetscFunctionBeginUser;
  H5Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), value.empty() ? 1 : value.size());
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  H5Handle attr(H5Acreate2(obj, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose);
  SPHARK_CHECK_H5(attr.get(), "Cannot create attribute %s in %s", name, path);
  const char *data = value.empty() ? "" : value.c_str();
  SPHARK_CHECK_H5(H5Awrite(attr.get(), type.get(), data), "Cannot write attribute %s in %s", name,
                  path);
  PetscFunctionReturn(0);
}

// Creates group `name` in `parent` into *group.
inline PetscErrorCode CreateGroup(hid_t parent, const char *name, const char *path,
                                  H5Handle *group) {
  PetscFunctionBeginUser;
  *group = H5Handle(H5Gcreate2(parent, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  SPHARK_CHECK_H5(group->get(), "Cannot create group %s in %s", name, path);
  PetscFunctionReturn(0);
}

}  // namespace sphark::io
