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

# --- tests are registered below, one block per area ---------------------

# --- projector properties (ALGORITHM.md section 1), both backends --------
sls_add_test(test_properties SOURCES test_properties.c ARGS reference)
add_test(NAME test_properties_opencl COMMAND test_properties opencl)
set_tests_properties(test_properties_opencl PROPERTIES SKIP_RETURN_CODE 77 LABELS opencl)

# --- sweep pipeline (issue 3), both backends -----------------------------
sls_add_test(test_sweep SOURCES test_sweep.c ARGS reference)
add_test(NAME test_sweep_opencl COMMAND test_sweep opencl)
set_tests_properties(test_sweep_opencl PROPERTIES SKIP_RETURN_CODE 77 LABELS opencl)
