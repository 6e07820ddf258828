cmake_minimum_required(VERSION 3.20)
project(sphark VERSION 0.1.0 DESCRIPTION "SPH as a method-of-lines integrator on PETSc and SUNDIALS"
        LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SPHARK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SPHARK_BUILD_BENCH "Build the Google Benchmark programs in bench/" ON)
option(SPHARK_NATIVE "Compile for this machine's CPU (-march=native)" OFF)
option(SPHARK_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang)" OFF)

# --- Dependencies (Debian 12 packages; see README) ---------------------------
# MPI first: the imported SUNDIALS::nvecpetsc target links MPI::MPI_C.
find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc)
find_package(SUNDIALS 6 REQUIRED COMPONENTS arkode cvode nvecpetsc sunnonlinsolfixedpoint
             sunlinsolspgmr)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# PETSc links the OpenMPI flavour of HDF5; use the same library.
set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 REQUIRED COMPONENTS C)
if(NOT HDF5_IS_PARALLEL)
  message(WARNING "HDF5 is not the parallel (MPI) flavour that PETSc links; install libhdf5-openmpi-dev")
endif()
find_package(OpenMP REQUIRED COMPONENTS CXX)

# --- Library -------------------------------------------------------------------
file(GLOB_RECURSE SPHARK_LIB_SOURCES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/src/kernels/*.cpp
     ${PROJECT_SOURCE_DIR}/src/neighbours/*.cpp
     ${PROJECT_SOURCE_DIR}/src/physics/*.cpp
     ${PROJECT_SOURCE_DIR}/src/state/*.cpp
     ${PROJECT_SOURCE_DIR}/src/integrators/*.cpp
     ${PROJECT_SOURCE_DIR}/src/io/*.cpp
     ${PROJECT_SOURCE_DIR}/src/scenes/*.cpp
     ${PROJECT_SOURCE_DIR}/src/util/*.cpp)
add_library(sphark ${SPHARK_LIB_SOURCES})
target_include_directories(sphark
  PUBLIC  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_include_directories(sphark SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(sphark PUBLIC ${HDF5_C_DEFINITIONS}
  SPHARK_VERSION="${PROJECT_VERSION}")
target_link_libraries(sphark PUBLIC
  PkgConfig::PETSC
  SUNDIALS::arkode SUNDIALS::cvode SUNDIALS::nvecpetsc SUNDIALS::sunnonlinsolfixedpoint
  SUNDIALS::sunlinsolspgmr
  Eigen3::Eigen ${HDF5_C_LIBRARIES} MPI::MPI_CXX MPI::MPI_C OpenMP::OpenMP_CXX)
# -ffp-contract=off: no fused multiply-adds behind the code's back (GCC contracts a * b + c in
# C++ even in ISO mode once FMA is available, e.g. with SPHARK_NATIVE); the exactness arguments
# of the neighbour search rely on every operation being rounded as written.
# -fno-math-errno: sqrt need not set errno, so the pair loops vectorise (results unchanged).
target_compile_options(sphark PRIVATE -Wall -Wextra -Wpedantic -fno-math-errno)
target_compile_options(sphark PUBLIC -ffp-contract=off)  # also for the inline code of the headers
# The pair loops: comparisons and selects may be computed for every lane (no FP traps are
# assumed: the loops never compute on padding, and no lane divides by zero), so they vectorise.
file(GLOB_RECURSE SPHARK_SCHEME_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/physics/schemes/*.cpp)
set_source_files_properties(
  ${PROJECT_SOURCE_DIR}/src/physics/hydro_forces.cpp
  ${PROJECT_SOURCE_DIR}/src/physics/hydro_smoothing_length.cpp
  ${SPHARK_SCHEME_SOURCES}
  PROPERTIES COMPILE_OPTIONS "-fno-trapping-math")
if(SPHARK_NATIVE)
  target_compile_options(sphark PUBLIC -march=native)
endif()

# --- The command-line program ---------------------------------------------------
file(GLOB SPHARK_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/app/*.cpp)
add_executable(sphark_app ${SPHARK_APP_SOURCES})
set_target_properties(sphark_app PROPERTIES OUTPUT_NAME sphark)
target_include_directories(sphark_app PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(sphark_app PRIVATE sphark)
target_compile_options(sphark_app PRIVATE -Wall -Wextra -Wpedantic)

# Plot scripts and tests use Debian's python3 (matplotlib, h5py, yt come from apt).
find_program(SPHARK_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SPHARK_PYTHON)
  find_program(SPHARK_PYTHON NAMES python3)
endif()

if(SPHARK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SPHARK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SPHARK_FUZZ)
  add_subdirectory(fuzz)
endif()
