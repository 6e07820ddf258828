# libFuzzer harnesses (clang; configure with -DSPHARK_FUZZ=ON and the library built with
# -fsanitize=fuzzer-no-link,address,undefined, as ./quickstart sanitize does). Each kept input in
# fuzz/corpus/<name>/ is replayed as a ctest (label "fuzz"): inputs found by fuzzing that once
# failed stay regression tests.
foreach(name snapshot_reader options)
  add_executable(fuzz_${name} fuzz_${name}.cpp ${PROJECT_SOURCE_DIR}/src/app/cli.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(fuzz_${name} PRIVATE sphark)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_test(NAME fuzz_${name}_corpus
           COMMAND fuzz_${name} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz_${name}_corpus PROPERTIES LABELS fuzz TIMEOUT 900
                       ENVIRONMENT "OMP_NUM_THREADS=1")
endforeach()
