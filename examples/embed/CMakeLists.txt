# The embedding examples as a project of their own, built against an installed sphark:
#   cmake -S examples/embed -B build-embed -DCMAKE_PREFIX_PATH=/where/sphark/is/installed
#   cmake --build build-embed
# find_package(sphark) brings PETSc, MPI, SUNDIALS, HDF5, OpenMP and Eigen along; one
# target_link_libraries line is the whole link set-up.
cmake_minimum_required(VERSION 3.20)
project(sphark_embed_examples LANGUAGES C CXX)

find_package(sphark 0.1 REQUIRED)
message(STATUS "sphark ${sphark_VERSION} from ${sphark_DIR}")

foreach(example ode_arkode custom_scene coupled)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${example}.cpp)
    add_executable(${example} ${example}.cpp)
    target_link_libraries(${example} PRIVATE sphark::sphark)
  endif()
endforeach()
