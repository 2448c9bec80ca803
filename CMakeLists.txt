cmake_minimum_required(VERSION 3.21)
project(sweepls VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(SWEEPLS_BUILD_TESTS "Build the test suite" ON)
option(SWEEPLS_BUILD_BENCH "Build sweepls-bench" ON)
option(SWEEPLS_BUILD_SHARED "Build the shared library too" ON)
option(SWEEPLS_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(SWEEPLS_FUZZ "Build libFuzzer targets (needs clang)" OFF)
# MPI for `mpirun -n R sweepls sweep` (the CLI only; the library never
# needs it): AUTO builds it when CMake finds MPI, ON requires it, OFF not.
set(SWEEPLS_MPI AUTO CACHE STRING "Build the CLI with MPI: AUTO, ON or OFF")
set_property(CACHE SWEEPLS_MPI PROPERTY STRINGS AUTO ON OFF)

# pip install . -Ccmake.define.SWEEPLS_PYTHON_LIBRARY=installed: the Python
# package alone, over an installed sweepls (cmake/python.cmake)
if(SKBUILD AND SWEEPLS_PYTHON_LIBRARY STREQUAL "installed")
  include(cmake/python.cmake)
  return()
endif()

find_package(OpenCL REQUIRED)
find_library(SWEEPLS_LIBM m)
find_package(Threads REQUIRED) # the mesh writers format with several threads

if(SWEEPLS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-Wall -Wextra -Wno-unused-parameter)
endif()

# --- kernels embedded at build time ------------------------------------
# kernels/*.h: layouts the host and the kernels share (concatenated before
# the .cl files that use them; the host includes them from kernels/)
file(GLOB SWEEPLS_KERNEL_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/kernels/*.cl
     ${PROJECT_SOURCE_DIR}/kernels/*.h)
list(SORT SWEEPLS_KERNEL_FILES)
set(SWEEPLS_KERNELS_C ${PROJECT_BINARY_DIR}/generated/sls_kernels_embedded.c)
add_custom_command(
  OUTPUT ${SWEEPLS_KERNELS_C}
  COMMAND ${CMAKE_COMMAND} -DOUT=${SWEEPLS_KERNELS_C} "-DFILES=${SWEEPLS_KERNEL_FILES}"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${SWEEPLS_KERNEL_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernels"
  VERBATIM)

# --- library -----------------------------------------------------------
file(GLOB SWEEPLS_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/host/src/*.c)
list(SORT SWEEPLS_LIB_SOURCES)

add_library(sweepls_obj OBJECT ${SWEEPLS_LIB_SOURCES} ${SWEEPLS_KERNELS_C})
set_target_properties(sweepls_obj PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(sweepls_obj PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/host/include>
  PRIVATE ${PROJECT_SOURCE_DIR}/host/src ${PROJECT_SOURCE_DIR}/kernels)
target_compile_definitions(sweepls_obj PUBLIC CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(sweepls_obj PUBLIC OpenCL::OpenCL)

add_library(sweepls_static STATIC $<TARGET_OBJECTS:sweepls_obj>)
set_target_properties(sweepls_static PROPERTIES OUTPUT_NAME sweepls EXPORT_NAME sweepls_static)
target_include_directories(sweepls_static PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/host/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_definitions(sweepls_static PUBLIC CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(sweepls_static PUBLIC OpenCL::OpenCL ${SWEEPLS_LIBM} Threads::Threads)
set(SWEEPLS_INSTALL_TARGETS sweepls_static)

if(SWEEPLS_BUILD_SHARED)
  add_library(sweepls_shared SHARED $<TARGET_OBJECTS:sweepls_obj>)
  set_target_properties(sweepls_shared PROPERTIES OUTPUT_NAME sweepls EXPORT_NAME sweepls
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
  target_include_directories(sweepls_shared PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/host/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_definitions(sweepls_shared PUBLIC CL_TARGET_OPENCL_VERSION=120)
  target_link_libraries(sweepls_shared PUBLIC OpenCL::OpenCL ${SWEEPLS_LIBM} Threads::Threads)
  list(APPEND SWEEPLS_INSTALL_TARGETS sweepls_shared)
  add_library(sweepls::sweepls ALIAS sweepls_shared)
else()
  set_target_properties(sweepls_static PROPERTIES EXPORT_NAME sweepls)
  add_library(sweepls::sweepls ALIAS sweepls_static)
endif()

# --- CLI ---------------------------------------------------------------
file(GLOB SWEEPLS_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/host/cli/*.c)
list(SORT SWEEPLS_CLI_SOURCES)
add_executable(sweepls_cli ${SWEEPLS_CLI_SOURCES})
set_target_properties(sweepls_cli PROPERTIES OUTPUT_NAME sweepls)
target_include_directories(sweepls_cli PRIVATE ${PROJECT_SOURCE_DIR}/host/cli ${PROJECT_SOURCE_DIR}/host/src)
target_link_libraries(sweepls_cli PRIVATE sweepls_static)
set(SWEEPLS_HAVE_MPI OFF)
if(SWEEPLS_MPI STREQUAL "ON")
  find_package(MPI REQUIRED COMPONENTS C)
  set(SWEEPLS_HAVE_MPI ON)
elseif(SWEEPLS_MPI STREQUAL "AUTO")
  find_package(MPI QUIET COMPONENTS C)
  set(SWEEPLS_HAVE_MPI ${MPI_C_FOUND})
elseif(NOT SWEEPLS_MPI STREQUAL "OFF")
  message(FATAL_ERROR "SWEEPLS_MPI must be AUTO, ON or OFF, not '${SWEEPLS_MPI}'")
endif()
if(SWEEPLS_HAVE_MPI)
  target_link_libraries(sweepls_cli PRIVATE MPI::MPI_C)
  target_compile_definitions(sweepls_cli PRIVATE SWEEPLS_HAVE_MPI=1)
  message(STATUS "sweepls: the CLI is built with MPI (${MPI_C_LIBRARIES})")
else()
  message(STATUS "sweepls: the CLI is built without MPI")
endif()

# --- Python package (python/sweepls) and the CLI's report command --------
include(cmake/python.cmake)

# --- install -----------------------------------------------------------
install(TARGETS ${SWEEPLS_INSTALL_TARGETS} EXPORT sweeplsTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS sweepls_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY host/include/sweepls DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT sweeplsTargets NAMESPACE sweepls:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sweepls)
configure_package_config_file(cmake/sweeplsConfig.cmake.in
  ${PROJECT_BINARY_DIR}/sweeplsConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sweepls)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/sweeplsConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/sweeplsConfig.cmake ${PROJECT_BINARY_DIR}/sweeplsConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sweepls)
configure_file(cmake/sweepls.pc.in ${PROJECT_BINARY_DIR}/sweepls.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/sweepls.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# --- libFuzzer targets (tests/fuzz, issue 4) ----------------------------
if(SWEEPLS_FUZZ)
  include(${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz.cmake)
endif()

# --- tests and bench ---------------------------------------------------
if(SWEEPLS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SWEEPLS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
