# sweepls-bench (issue 5).  The bench links the static library and uses its
# internal headers (host/src: opencl_stage.h, reference_internal.h,
# sweep_internal.h) and the tests' random batches (tests/sls_testgen.c).
add_executable(sweepls_bench sweepls_bench.c bench_scalar.c ${PROJECT_SOURCE_DIR}/tests/sls_testgen.c)
set_target_properties(sweepls_bench PROPERTIES OUTPUT_NAME sweepls-bench)
target_include_directories(sweepls_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/host/src ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(sweepls_bench PRIVATE sweepls_static)
target_compile_definitions(sweepls_bench PRIVATE
  SWEEPLS_CLI_PATH="$<TARGET_FILE:sweepls_cli>"
  SWEEPLS_PEERS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/peers")
add_dependencies(sweepls_bench sweepls_cli)

# Smoke run only (tiny sizes, 2 repetitions): checks that every stage and
# peer runs and that the JSON is well formed; it asserts no timing.
if(SWEEPLS_BUILD_TESTS)
  add_test(NAME bench_smoke
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/smoke.sh $<TARGET_FILE:sweepls_bench>
            ${CMAKE_CURRENT_BINARY_DIR}/smoke_work)
  set_tests_properties(bench_smoke PROPERTIES LABELS bench TIMEOUT 300)
endif()
