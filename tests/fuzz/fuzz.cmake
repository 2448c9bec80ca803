# libFuzzer targets (option SWEEPLS_FUZZ; needs clang).  Included from the
# top-level CMakeLists.txt so that the embedded-kernels source generated
# there can be compiled here too.  The library sources are compiled a second
# time, instrumented (fuzzer-no-link + ASan + UBSan), into sweepls_fuzzlib;
# the rest of the tree is built as usual.
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SWEEPLS_FUZZ needs clang (configure with -DCMAKE_C_COMPILER=clang)")
endif()
set(SWEEPLS_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
add_library(sweepls_fuzzlib STATIC ${SWEEPLS_LIB_SOURCES} ${SWEEPLS_KERNELS_C})
target_include_directories(sweepls_fuzzlib PUBLIC ${PROJECT_SOURCE_DIR}/host/include
                           PRIVATE ${PROJECT_SOURCE_DIR}/host/src ${PROJECT_SOURCE_DIR}/kernels)
target_compile_definitions(sweepls_fuzzlib PUBLIC CL_TARGET_OPENCL_VERSION=120)
target_compile_options(sweepls_fuzzlib PRIVATE -fsanitize=fuzzer-no-link ${SWEEPLS_FUZZ_FLAGS})
target_link_libraries(sweepls_fuzzlib PUBLIC OpenCL::OpenCL ${SWEEPLS_LIBM})
foreach(fz batch volume vtk msh)
  add_executable(fuzz_${fz} ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_${fz}.c)
  target_compile_options(fuzz_${fz} PRIVATE -fsanitize=fuzzer ${SWEEPLS_FUZZ_FLAGS})
  target_link_options(fuzz_${fz} PRIVATE -fsanitize=fuzzer ${SWEEPLS_FUZZ_FLAGS})
  target_link_libraries(fuzz_${fz} PRIVATE sweepls_fuzzlib)
endforeach()
