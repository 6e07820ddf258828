# Every tests/test_*.cpp is one GoogleTest program; its tests are registered with CTest.
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB SPHARK_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# test_parallel runs under mpiexec (below), not discovered on one rank.
list(REMOVE_ITEM SPHARK_TEST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_parallel.cpp)
foreach(src ${SPHARK_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/petsc_environment.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE sphark GTest::gtest)
  target_compile_definitions(${name} PRIVATE
    SPHARK_EXE="$<TARGET_FILE:sphark_app>"
    SPHARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SPHARK_PYTHON="${SPHARK_PYTHON}")
  add_dependencies(${name} sphark_app)
  # One thread per test: ctest runs tests side by side on a small machine. Tests of threading
  # set their thread counts themselves.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 600 ENVIRONMENT "OMP_NUM_THREADS=1")
endforeach()

# SPH across MPI ranks: one launch on 2 ranks, one on 4 (oversubscribed: the tests compare
# results, not speed); each also checks the ranks below its count (tests/test_parallel.cpp).
add_executable(test_parallel ${CMAKE_CURRENT_SOURCE_DIR}/test_parallel.cpp ${CMAKE_CURRENT_SOURCE_DIR}/petsc_environment.cpp)
target_include_directories(test_parallel PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_parallel PRIVATE sphark GTest::gtest)
target_compile_definitions(test_parallel PRIVATE SPHARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
foreach(ranks 2 4)
  set(extra "")
  if(ranks GREATER 2)
    set(extra --oversubscribe)
  endif()
  add_test(NAME parallel_${ranks}_ranks
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} ${extra} $<TARGET_FILE:test_parallel>)
  set_tests_properties(parallel_${ranks}_ranks PROPERTIES TIMEOUT 600 PROCESSORS 2
                       ENVIRONMENT "OMP_NUM_THREADS=1;OMPI_MCA_mpi_yield_when_idle=1")
endforeach()

# Script tests: drive the `sphark` program from Python (h5py, yt) for file handling.
file(GLOB SPHARK_SCRIPT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/script_*.py)
foreach(script ${SPHARK_SCRIPT_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME ${name}
           COMMAND ${SPHARK_PYTHON} ${script} $<TARGET_FILE:sphark_app> ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES TIMEOUT 900 ENVIRONMENT "OMP_NUM_THREADS=1")
endforeach()

# The XDMF checker: reads an .xmf with the XDMF 3 library (libxdmf-dev), the library ParaView's
# default Xdmf3 reader is built on, for tests/script_formats.py.
find_path(SPHARK_XDMF_INCLUDE Xdmf.hpp)
find_library(SPHARK_XDMF_LIB NAMES Xdmf libXdmf.so.3)
find_library(SPHARK_XDMFCORE_LIB NAMES XdmfCore libXdmfCore.so.3)
find_path(SPHARK_LIBXML2_INCLUDE libxml/xmlexports.h PATH_SUFFIXES libxml2)
if(SPHARK_XDMF_INCLUDE AND SPHARK_XDMF_LIB AND SPHARK_XDMFCORE_LIB AND SPHARK_LIBXML2_INCLUDE)
  add_executable(xdmf_check ${CMAKE_CURRENT_SOURCE_DIR}/xdmf/xdmf_check.cpp)
  target_include_directories(xdmf_check SYSTEM PRIVATE ${SPHARK_XDMF_INCLUDE} ${SPHARK_LIBXML2_INCLUDE})
  target_link_libraries(xdmf_check PRIVATE ${SPHARK_XDMF_LIB} ${SPHARK_XDMFCORE_LIB})
  set(SPHARK_XDMF_CHECK $<TARGET_FILE:xdmf_check>)
else()
  message(WARNING "libxdmf-dev not found: tests/script_formats.py will fail its XDMF checks (install libxdmf-dev)")
  set(SPHARK_XDMF_CHECK "")
endif()
if(TEST script_formats)
  set_tests_properties(script_formats PROPERTIES ENVIRONMENT
                       "OMP_NUM_THREADS=1;SPHARK_XDMF_CHECK=${SPHARK_XDMF_CHECK}")
endif()

# The reference data shipped in tests/data/ is what its generator writes (independent 50-digit
# exact Riemann solver, mpmath).
add_test(NAME sod_reference_data
         COMMAND ${SPHARK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/data/make_sod_reference.py --check
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/sod_exact_t0.2.csv)

# The stress suite (tests/script_stress.py): ctest -L stress runs it alone.
if(TEST script_stress)
  set_tests_properties(script_stress PROPERTIES LABELS stress)
endif()

# The installed package: cmake --install into a temporary prefix, then examples/embed built
# against it with find_package(sphark) and with pkg-config, run and checked.
add_test(NAME install_examples
         COMMAND ${SPHARK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/install_check.py ${PROJECT_BINARY_DIR})
set_tests_properties(install_examples PROPERTIES TIMEOUT 900 ENVIRONMENT "OMP_NUM_THREADS=1")

# The Python module (python/sphark_module.cpp) through examples/python/sod.py against sphark run.
if(SPHARK_HAVE_PYTHON_MODULE)
  add_test(NAME python_sod
           COMMAND ${SPHARK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python_sod.py $<TARGET_FILE:sphark_app>
                   ${PROJECT_SOURCE_DIR} $<TARGET_FILE_DIR:sphark_python>)
  set_tests_properties(python_sod PROPERTIES TIMEOUT 900 ENVIRONMENT "OMP_NUM_THREADS=1")
endif()

# The parallel snapshot I/O on several ranks (tests/mpi/pario_tool.cpp, driven by
# tests/script_parallel_io.py under mpiexec).
add_executable(pario_tool ${CMAKE_CURRENT_SOURCE_DIR}/mpi/pario_tool.cpp ${PROJECT_SOURCE_DIR}/src/app/cli.cpp)
target_include_directories(pario_tool PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(pario_tool PRIVATE sphark)
if(TEST script_parallel_density)
  set_tests_properties(script_parallel_density PROPERTIES PROCESSORS 2 ENVIRONMENT
                       "OMP_NUM_THREADS=1;MPIEXEC=${MPIEXEC_EXECUTABLE}")
endif()
if(TEST script_parallel_io)
  set_tests_properties(script_parallel_io PROPERTIES ENVIRONMENT
                       "OMP_NUM_THREADS=1;SPHARK_PARIO_TOOL=$<TARGET_FILE:pario_tool>;MPIEXEC=${MPIEXEC_EXECUTABLE}")
endif()
