// The Python module `sphark` (pybind11): sphark::Problem and the TS types for petsc4py programs.
// It takes and returns petsc4py objects (PETSc.TS, PETSc.Vec) through petsc4py's C API and gives
// numpy copies of the particle arrays. PETSc itself is initialised by petsc4py (petsc4py.init),
// not here; docs/embedding.md ("Python") shows the whole use.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <petsc4py/petsc4py.h>

#include <stdexcept>
#include <string>

#include "sphark/integrators.hpp"
#include "sphark/problem.hpp"
#include "sphark/startup.hpp"
#include "sphark/version.hpp"

namespace py = pybind11;

namespace {

// A PETSc error as a Python exception with PETSc's own message.
void Check(PetscErrorCode ierr, const char *what) {
  if (!ierr) return;
  const char *text = nullptr;
  char *specific = nullptr;
  PetscErrorMessage(ierr, &text, &specific);
  throw std::runtime_error(std::string("sphark.") + what + ": PETSc error " + std::to_string((int)ierr) +
                           (text ? std::string(" (") + text + ")" : std::string()) +
                           "; the message above says what went wrong");
}

// petsc4py's C API, imported at the first use rather than at `import sphark`: importing
// petsc4py.PETSc initialises PETSc, and a program must be able to call sphark.prepare_mpi() and
// petsc4py.init(args) first.
void RequirePetsc() {
  static bool imported = false;
  if (!imported) {
    if (import_petsc4py() < 0) throw py::error_already_set();
    imported = true;
  }
  PetscBool initialised;
  PetscInitialized(&initialised);
  if (!initialised)
    throw std::runtime_error("sphark: PETSc is not initialised: call petsc4py.init(sys.argv) and "
                             "import PETSc from petsc4py before using sphark");
}

TS AsTS(const py::object &obj) {
  RequirePetsc();
  TS ts = PyPetscTS_Get(obj.ptr());
  if (!ts) throw py::error_already_set();
  return ts;
}

Vec AsVec(const py::object &obj) {
  RequirePetsc();
  Vec v = PyPetscVec_Get(obj.ptr());
  if (!v) throw py::error_already_set();
  return v;
}

// A petsc4py Vec owning a reference to v (ours is released).
py::object FromVec(Vec v) {
  RequirePetsc();
  PyObject *o = PyPetscVec_New(v);
  VecDestroy(&v);
  if (!o) throw py::error_already_set();
  return py::reinterpret_steal<py::object>(o);
}

py::array_t<double> Array(const std::vector<double> &v, size_t n, size_t per) {
  py::array_t<double> a(per == 1 ? std::vector<py::ssize_t>{(py::ssize_t)n}
                                 : std::vector<py::ssize_t>{(py::ssize_t)n, (py::ssize_t)per});
  std::copy(v.begin(), v.begin() + std::min(v.size(), n * per), a.mutable_data());
  return a;
}

// Positions or velocities: 3 stored per particle, dim returned.
py::array_t<double> Vectors(const std::vector<double> &v, size_t n, int dim) {
  py::array_t<double> a({(py::ssize_t)n, (py::ssize_t)dim});
  auto m = a.mutable_unchecked<2>();
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < dim; ++k) m(i, k) = v[3 * i + k];
  return a;
}

std::vector<double> Flat3(const py::array_t<double, py::array::c_style | py::array::forcecast> &a, size_t n,
                          const char *what) {
  if (a.ndim() != 2 || (size_t)a.shape(0) != n || a.shape(1) < 1 || a.shape(1) > 3)
    throw std::invalid_argument(std::string("sphark.Problem.set_particles: ") + what +
                                " must be an (n, dim) array with the particles' rows");
  std::vector<double> out(3 * n, 0.0);
  auto r = a.unchecked<2>();
  for (size_t i = 0; i < n; ++i)
    for (py::ssize_t k = 0; k < a.shape(1); ++k) out[3 * i + k] = r(i, k);
  return out;
}

}  // namespace

PYBIND11_MODULE(sphark, m) {
  m.doc() = "sphark: SPH as a method-of-lines integrator on PETSc TS (petsc4py objects in and out)";
  m.attr("__version__") = SPHARK_VERSION;
  m.def("version_line", []() { return std::string(sphark::VersionLine()); },
        "sphark's version and those of the PETSc and SUNDIALS it was built with");
  m.def("prepare_mpi", []() { sphark::PrepareSingletonMpi(); },
        "Call before petsc4py.init in a program started without mpiexec: a fast singleton MPI start");
  m.def("register_ts_types", []() {
          RequirePetsc();
          Check(sphark::RegisterTSTypes(), "register_ts_types");
        },
        "Adds the TS types 'arkode' (SUNDIALS ARKODE) and 'cvode' (SUNDIALS CVODE) to PETSc");

  py::class_<sphark::Problem>(m, "Problem", "The SPH problem (include/sphark/problem.hpp)")
      .def(py::init([]() {
        RequirePetsc();
        return new sphark::Problem(PETSC_COMM_WORLD);
      }))
      .def("set_from_options", [](sphark::Problem &p) { Check(p.SetFromOptions(), "Problem.set_from_options"); },
           "Reads -sph_atol_* and -sph_implicit_jacobian")
      .def("set_physics_from_options",
           [](sphark::Problem &p) { Check(p.SetPhysicsFromOptions(), "Problem.set_physics_from_options"); },
           "Reads the physics options -sph_* as `sphark run` does")
      .def("set_scene", [](sphark::Problem &p, const std::string &name) { Check(p.SetScene(name.c_str()), "Problem.set_scene"); },
           py::arg("name"), "A registered scene (reads its -scene_* options)")
      .def("set_particles_from_scene",
           [](sphark::Problem &p) { Check(p.SetParticlesFromScene(), "Problem.set_particles_from_scene"); })
      .def("set_particles_from_snapshot",
           [](sphark::Problem &p, const std::string &path) {
             Check(p.SetParticlesFromSnapshot(path.c_str()), "Problem.set_particles_from_snapshot");
           },
           py::arg("path"))
      .def("set_particles",
           [](sphark::Problem &p, py::array_t<double, py::array::c_style | py::array::forcecast> x,
              py::array_t<double, py::array::c_style | py::array::forcecast> v,
              py::array_t<double, py::array::c_style | py::array::forcecast> mass,
              py::array_t<double, py::array::c_style | py::array::forcecast> energy, std::vector<double> box,
              std::vector<bool> periodic, double time) {
             const size_t n = (size_t)mass.size();
             sphark::HydroInitialState s;
             s.parts.box.dim = (int)box.size();
             if (box.size() < 1 || box.size() > 3 || periodic.size() != box.size())
               throw std::invalid_argument("sphark.Problem.set_particles: box (lengths) and periodic need 1-3 entries each");
             for (size_t k = 0; k < box.size(); ++k)
               s.parts.box.lo[k] = 0, s.parts.box.len[k] = box[k], s.parts.box.periodic[k] = periodic[k];
             s.parts.x = Flat3(x, n, "x");
             s.velocity = Flat3(v, n, "v");
             s.parts.mass.assign(mass.data(), mass.data() + n);
             if ((size_t)energy.size() == n) s.energy.assign(energy.data(), energy.data() + n);
             s.parts.id.resize(n);
             for (size_t i = 0; i < n; ++i) s.parts.id[i] = (std::int64_t)i;
             s.parts.time = time;
             Check(p.SetParticles(std::move(s)), "Problem.set_particles");
           },
           py::arg("x"), py::arg("v"), py::arg("mass"), py::arg("energy"), py::arg("box"), py::arg("periodic"),
           py::arg("time") = 0.0,
           "Particles from arrays: x and v (n, dim), mass and energy (n,), the box lengths from 0 and "
           "their periodicity per axis")
      .def("set_up", [](sphark::Problem &p) { Check(p.SetUp(), "Problem.set_up"); })
      .def("create_state",
           [](sphark::Problem &p) {
             Vec Y;
             Check(p.CreateState(&Y), "Problem.create_state");
             return FromVec(Y);
           },
           "A new PETSc.Vec with the initial state")
      .def("set_up_ts",
           [](sphark::Problem &p, py::object ts, py::object Y) {
             Check(p.SetUpTS(AsTS(ts), AsVec(Y)), "Problem.set_up_ts");
           },
           py::arg("ts"), py::arg("Y"), py::keep_alive<2, 1>(),
           "Attaches the SPH problem to a PETSc.TS (call ts.setFromOptions() after it)")
      .def("view_state",
           [](sphark::Problem &p, py::object Y) {
             sphark::ProblemStateView v;
             Check(p.ViewState(AsVec(Y), &v), "Problem.view_state");
             const size_t n = (size_t)p.size();
             py::dict d;
             d["x"] = Vectors(v.parts.x, n, p.dim());
             d["v"] = Vectors(v.velocity, n, p.dim());
             d["mass"] = Array(v.parts.mass, n, 1);
             if (!v.energy.empty()) d["u"] = Array(v.energy, n, 1);
             d["h"] = Array(v.aux.h, n, 1);
             d["rho"] = Array(v.aux.rho, n, 1);
             d["P"] = Array(v.aux.pressure, n, 1);
             d["c"] = Array(v.aux.sound_speed, n, 1);
             return d;
           },
           py::arg("Y"),
           "numpy copies of the state at Y: x, v (wrapped positions, velocities), mass, u (specific "
           "internal energy), and h, rho, P, c of an evaluation at Y")
      .def("totals",
           [](const sphark::Problem &p, py::object Y) {
             sphark::ProblemTotals t;
             Check(p.Totals(AsVec(Y), &t), "Problem.totals");
             py::dict d;
             d["mass"] = t.mass;
             d["momentum"] = py::make_tuple(t.momentum[0], t.momentum[1], t.momentum[2]);
             d["kinetic"] = t.kinetic;
             d["internal"] = t.internal;
             d["energy"] = t.energy();
             return d;
           },
           py::arg("Y"))
      .def("errors",
           [](sphark::Problem &p, py::object Y, double t) {
             std::vector<std::pair<std::string, double>> e;
             Check(p.Errors(AsVec(Y), t, &e), "Problem.errors");
             py::dict d;
             for (const auto &[k, v] : e) d[py::str(k)] = v;
             return d;
           },
           py::arg("Y"), py::arg("t"), "The scene's error norms against its exact solution at (Y, t)")
      .def("write_snapshot",
           [](sphark::Problem &p, const std::string &path, py::object Y, double t) {
             Check(p.WriteSnapshot(path, AsVec(Y), t), "Problem.write_snapshot");
           },
           py::arg("path"), py::arg("Y"), py::arg("t"))
      .def_property_readonly("size", &sphark::Problem::size)
      .def_property_readonly("dim", &sphark::Problem::dim)
      .def_property_readonly("name", [](const sphark::Problem &p) { return std::string(p.name()); })
      .def_property_readonly("start_time", &sphark::Problem::start_time)
      .def_property_readonly("block_size", [](const sphark::Problem &p) { return p.layout().bs; })
      .def_property_readonly("rhs_calls", [](sphark::Problem &p) { return p.hydro().rhs_calls(); });
}
