# Test suite.  Tests that need an OpenCL device exit 77 when there is none
# (ctest SKIP_RETURN_CODE) and carry the label "opencl".

# sls_add_test(NAME SOURCES a.c b.c [LABELS l1 l2] [ARGS ...] [TIMEOUT s])
function(sls_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LABELS;ARGS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/host/src)
  target_link_libraries(${name} PRIVATE sweepls_static)
  add_test(NAME ${name} COMMAND ${name} ${T_ARGS})
  set(props SKIP_RETURN_CODE 77)
  if(T_LABELS)
    list(APPEND props LABELS "${T_LABELS}")
  endif()
  if(T_TIMEOUT)
    list(APPEND props TIMEOUT ${T_TIMEOUT})
  endif()
  set_tests_properties(${name} PROPERTIES ${props})
endfunction()

# --- the projector (ALGORITHM.md section 1): its properties on both backends,
# the kernels against the reference, G against exact rationals far from the
# origin, the transfer paths and segment shapes, the float fallback ---------
sls_add_test(test_properties SOURCES test_properties.c ARGS reference)
add_test(NAME test_properties_opencl COMMAND test_properties opencl)
set_tests_properties(test_properties_opencl PROPERTIES SKIP_RETURN_CODE 77 LABELS opencl)
sls_add_test(test_opencl_vs_reference SOURCES test_opencl_vs_reference.c sls_testgen.c
             LABELS opencl TIMEOUT 600)
add_test(NAME test_g_exact
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/g_exact.py $<TARGET_FILE:sweepls_cli>
          ${CMAKE_CURRENT_BINARY_DIR}/g_exact_work)
set_tests_properties(test_g_exact PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "cli;opencl")
add_test(NAME test_transfers
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_transfers.sh $<TARGET_FILE:sweepls_cli>
          ${CMAKE_CURRENT_SOURCE_DIR}/oclgrind/make_mix.py ${CMAKE_CURRENT_BINARY_DIR}/transfers_work)
set_tests_properties(test_transfers PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "cli;opencl")
add_test(NAME test_no_fp64
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_no_fp64.sh $<TARGET_FILE:sweepls_cli>
          ${CMAKE_CURRENT_SOURCE_DIR}/data/sample.batch ${CMAKE_CURRENT_BINARY_DIR}/no_fp64_work)
set_tests_properties(test_no_fp64 PROPERTIES SKIP_RETURN_CODE 77 LABELS "cli;opencl")

# --- the batch format, the JSON Lines results, the command line -----------
sls_add_test(test_batch_io SOURCES test_batch_io.c TIMEOUT 60)
sls_add_test(test_jsonl SOURCES test_jsonl.c TIMEOUT 60)
add_executable(jsonl_lint jsonl_lint.c)
add_test(NAME test_cli
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh $<TARGET_FILE:sweepls_cli>
          $<TARGET_FILE:jsonl_lint> ${CMAKE_CURRENT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
set_tests_properties(test_cli PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS cli)
add_test(NAME test_cli_opencl
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli_opencl.sh $<TARGET_FILE:sweepls_cli>
          $<TARGET_FILE:jsonl_lint> ${CMAKE_CURRENT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/cli_work_opencl)
set_tests_properties(test_cli_opencl PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "cli;opencl")

# --- volumes and sweeps (ALGORITHM.md section 2): the volume format and its
# topology, the built-in generators, the pipeline on both backends ----------
sls_add_test(test_volume SOURCES test_volume.c TIMEOUT 60)
sls_add_test(test_gen SOURCES test_gen.c TIMEOUT 120)
sls_add_test(test_sweep SOURCES test_sweep.c ARGS reference)
add_test(NAME test_sweep_opencl COMMAND test_sweep opencl)
set_tests_properties(test_sweep_opencl PROPERTIES SKIP_RETURN_CODE 77 LABELS opencl)
sls_add_test(test_sweep_gen SOURCES test_sweep_gen.c ARGS reference)
add_test(NAME test_sweep_gen_opencl COMMAND test_sweep_gen opencl)
set_tests_properties(test_sweep_gen_opencl PROPERTIES SKIP_RETURN_CODE 77 LABELS opencl)

# --- hex quality (ALGORITHM.md section 3): the reference and the kernel -----
sls_add_test(test_quality SOURCES test_quality.c TIMEOUT 60)
sls_add_test(test_quality_cl SOURCES test_quality_cl.c LABELS opencl TIMEOUT 300)

# --- mesh files: the writers and their numbers, read back by meshio, VTK and
# gmsh; meshes that gmsh wrote, read by sweepls ----------------------------
sls_add_test(test_mesh_io SOURCES test_mesh_io.c TIMEOUT 60)
add_executable(mesh_export mesh_export.c)
target_include_directories(mesh_export PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(mesh_export PRIVATE sweepls_static)
foreach(chk meshio vtk gmsh)
  add_test(NAME test_mesh_${chk}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mesh_crosscheck.py ${chk}
            $<TARGET_FILE:mesh_export> ${CMAKE_CURRENT_BINARY_DIR}/mesh_${chk}_work)
  set_tests_properties(test_mesh_${chk} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS python)
endforeach()
sls_add_test(test_mesh_numbers SOURCES test_mesh_numbers.c TIMEOUT 120)
add_test(NAME test_read_gmsh
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_read_gmsh.sh $<TARGET_FILE:sweepls_cli>
          ${PROJECT_SOURCE_DIR}/bench/peers/rotated.geo ${CMAKE_CURRENT_BINARY_DIR}/read_gmsh_work)
set_tests_properties(test_read_gmsh PROPERTIES SKIP_RETURN_CODE 77 LABELS "cli;peers")

# --- gmsh models: the .msh model reader and writer; models built with gmsh's
# Python API, swept and checked; the example script -------------------------
sls_add_test(test_msh_io SOURCES test_msh_io.c ARGS ${CMAKE_CURRENT_SOURCE_DIR}/data TIMEOUT 120)
foreach(be reference opencl)
  add_test(NAME test_models_${be}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/model/test_models.py $<TARGET_FILE:sweepls_cli>
            ${CMAKE_CURRENT_BINARY_DIR}/models_work_${be} ${be})
  set_tests_properties(test_models_${be} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "cli;python;models")
endforeach()
set_tests_properties(test_models_opencl PROPERTIES LABELS "cli;python;models;opencl")
add_test(NAME test_example
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_example.sh $<TARGET_FILE:sweepls_cli>
          ${PROJECT_SOURCE_DIR}/examples ${CMAKE_CURRENT_BINARY_DIR}/example_work)
set_tests_properties(test_example PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS "cli;python;models")

# --- bounded memory and many processes: the spill stream, --memory sweeps,
# MPI ranks, and the streaming benchmark's script ---------------------------
sls_add_test(test_stream SOURCES test_stream.c ARGS ${CMAKE_CURRENT_BINARY_DIR} TIMEOUT 120 LABELS stream)
add_executable(peak_rss peak_rss.c)
# asan: memory is not measured (the sanitizer's quarantine and shadow
# memory are not the sweep's) and Open MPI's own leaks are not reported
if(SWEEPLS_SANITIZE)
  set(SWEEPLS_BUILD_KIND asan)
else()
  set(SWEEPLS_BUILD_KIND plain)
endif()
foreach(be reference opencl)
  add_test(NAME test_stream_${be}
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_stream.sh $<TARGET_FILE:sweepls_cli> $<TARGET_FILE:peak_rss>
            ${CMAKE_CURRENT_BINARY_DIR}/stream_work_${be} ${be} ${SWEEPLS_BUILD_KIND})
  set_tests_properties(test_stream_${be} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS "cli;stream")
endforeach()
set_tests_properties(test_stream_opencl PROPERTIES LABELS "cli;stream;opencl")
if(SWEEPLS_HAVE_MPI)
  set(SWEEPLS_MPIEXEC ${MPIEXEC_EXECUTABLE})
else()
  set(SWEEPLS_MPIEXEC none)
endif()
add_test(NAME test_mpi
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_mpi.sh $<TARGET_FILE:sweepls_cli> ${SWEEPLS_MPIEXEC}
          ${CMAKE_CURRENT_SOURCE_DIR}/data/models ${CMAKE_CURRENT_BINARY_DIR}/mpi_work ${SWEEPLS_BUILD_KIND})
set_tests_properties(test_mpi PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 LABELS "cli;mpi")
# the streaming figures' script runs (tiny sizes, one repetition; it asserts no timing);
# in the sanitizer build without its MPI part (Open MPI's leaks: see test_mpi)
if(SWEEPLS_SANITIZE)
  set(SWEEPLS_SMOKE_PARTS series,big)
else()
  set(SWEEPLS_SMOKE_PARTS series,big,ranks)
endif()
add_test(NAME bench_streaming_smoke
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/streaming.py --cli $<TARGET_FILE:sweepls_cli>
          --dir ${CMAKE_CURRENT_BINARY_DIR}/bench_streaming_smoke --count 12 --series 4,8 --ranks-count 6 --reps 1 --ranks-reps 1
          --budget 2M --mpirun ${SWEEPLS_MPIEXEC} --only ${SWEEPLS_SMOKE_PARTS} --json ${CMAKE_CURRENT_BINARY_DIR}/bench_streaming_smoke.json)
set_tests_properties(bench_streaming_smoke PROPERTIES LABELS bench TIMEOUT 300)

# --- the Python package: pytest over the build tree's library ---------------
# (not in the sanitizer build: it has no shared library, and python cannot
# load an ASan one without preloading the runtime)
if(TARGET sweepls_shared AND NOT SWEEPLS_SANITIZE)
  foreach(t project sweep sweep_models report pip_install pyvista)
    add_test(NAME test_python_${t}
      COMMAND ${SWEEPLS_PYTHON} -m pytest -q -p no:cacheprovider --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest_${t}
              ${CMAKE_CURRENT_SOURCE_DIR}/python/test_${t}.py)
    set_tests_properties(test_python_${t} PROPERTIES LABELS python TIMEOUT 900 ENVIRONMENT
      "SWEEPLS_LIBRARY=$<TARGET_FILE:sweepls_shared>;SWEEPLS_CLI=$<TARGET_FILE:sweepls_cli>;SWEEPLS_BUILD_DIR=${PROJECT_BINARY_DIR};PYTHONPATH=${PROJECT_SOURCE_DIR}/python")
  endforeach()
  # the bench stage python_project runs (tiny size; it asserts no timing)
  add_test(NAME bench_python_smoke
    COMMAND ${SWEEPLS_PYTHON} ${PROJECT_SOURCE_DIR}/bench/python_project.py --size tiny --reps 2
            --json ${CMAKE_CURRENT_BINARY_DIR}/bench_python_smoke.json)
  set_tests_properties(bench_python_smoke PROPERTIES LABELS "bench;python" TIMEOUT 300 ENVIRONMENT
    "SWEEPLS_LIBRARY=$<TARGET_FILE:sweepls_shared>")
endif()

# --- bad input and faults: huge header counts, the bad-input table, injected
# faults, valgrind -----------------------------------------------------------
sls_add_test(test_huge_counts SOURCES test_huge_counts.c TIMEOUT 60)
foreach(be reference opencl)
  add_test(NAME test_bad_table_${be}
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/bad/run_table.sh $<TARGET_FILE:sweepls_cli>
            ${CMAKE_CURRENT_SOURCE_DIR}/bad ${CMAKE_CURRENT_BINARY_DIR}/bad_work_${be} ${be})
  set_tests_properties(test_bad_table_${be} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "cli;bad")
endforeach()
set_tests_properties(test_bad_table_opencl PROPERTIES LABELS "cli;bad;opencl")
add_test(NAME test_faults
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/bad/test_faults.sh $<TARGET_FILE:sweepls_cli>
          ${CMAKE_CURRENT_SOURCE_DIR}/bad ${PROJECT_SOURCE_DIR}/kernels ${CMAKE_CURRENT_BINARY_DIR}/faults_work)
set_tests_properties(test_faults PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "cli;bad;opencl")
# valgrind and ASan do not mix: only in a build without SWEEPLS_SANITIZE
if(NOT SWEEPLS_SANITIZE)
  add_test(NAME test_valgrind
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/valgrind/test_valgrind.sh $<TARGET_FILE:sweepls_cli>
            ${CMAKE_CURRENT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/valgrind_work)
  set_tests_properties(test_valgrind PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS valgrind)
endif()

# --- install: the exported package and sweepls.pc work for a consumer -----
add_test(NAME test_install COMMAND sh ${PROJECT_SOURCE_DIR}/tests/install/run.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(test_install PROPERTIES LABELS install)

# --- the sources' format: clang-format 14 with .clang-format, no change ----
add_test(NAME test_format COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/format/check_format.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(test_format PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS format)
