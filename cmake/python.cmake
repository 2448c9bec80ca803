# The Python package (python/sweepls, a ctypes binding of libsweepls).
#
# - A normal build: the CLI's `report` command learns where the
#   interpreter, the package and the shared library are (build tree or
#   install), and `cmake --install` puts the package in
#   share/sweepls/python.
# - scikit-build-core (`pip install .`, pyproject.toml; SKBUILD is set):
#   only the component "python" goes into the wheel: the package files, and
#   either the shared library built here (SWEEPLS_PYTHON_LIBRARY=bundle, the
#   default) or, with SWEEPLS_PYTHON_LIBRARY=installed, a _config.py naming
#   the libsweepls of an installed sweepls that find_package finds (nothing
#   is compiled then).
set(SWEEPLS_PYTHON_LIBRARY "bundle" CACHE STRING "pip install: bundle the library built here, or use an installed one")
set_property(CACHE SWEEPLS_PYTHON_LIBRARY PROPERTY STRINGS bundle installed)

if(SKBUILD)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/python/sweepls/ DESTINATION sweepls COMPONENT python
          PATTERN __pycache__ EXCLUDE)
  if(SWEEPLS_PYTHON_LIBRARY STREQUAL "installed")
    find_package(sweepls ${PROJECT_VERSION} EXACT CONFIG REQUIRED)
    if(TARGET sweepls::sweepls)
      get_target_property(_sls_lib sweepls::sweepls LOCATION)
    endif()
    if(NOT _sls_lib OR NOT EXISTS "${_sls_lib}")
      message(FATAL_ERROR "SWEEPLS_PYTHON_LIBRARY=installed: the installed sweepls has no shared library")
    endif()
    file(WRITE ${PROJECT_BINARY_DIR}/_config.py
         "# written by pip install (SWEEPLS_PYTHON_LIBRARY=installed)\nLIBRARY = \"${_sls_lib}\"\n")
    install(FILES ${PROJECT_BINARY_DIR}/_config.py DESTINATION sweepls COMPONENT python)
  else()
    if(NOT TARGET sweepls_shared)
      message(FATAL_ERROR "pip install needs SWEEPLS_BUILD_SHARED=ON")
    endif()
    install(FILES $<TARGET_FILE:sweepls_shared> DESTINATION sweepls RENAME libsweepls.so COMPONENT python)
  endif()
  return()
endif()

if(EXISTS /usr/bin/python3)
  set(_sls_py /usr/bin/python3) # Debian's, where python3-numpy & co. are
else()
  set(_sls_py python3)
endif()
set(SWEEPLS_PYTHON "${_sls_py}" CACHE STRING "Python interpreter that `sweepls report` runs")

target_compile_definitions(sweepls_cli PRIVATE
  SLS_CLI_PYTHON="${SWEEPLS_PYTHON}"
  SLS_CLI_BUILD_DIR="$<TARGET_FILE_DIR:sweepls_cli>"
  SLS_CLI_PY_BUILD_DIR="${PROJECT_SOURCE_DIR}/python"
  SLS_CLI_PY_INSTALL_REL="${CMAKE_INSTALL_DATADIR}/sweepls/python")
if(TARGET sweepls_shared)
  target_compile_definitions(sweepls_cli PRIVATE
    SLS_CLI_LIB_BUILD="$<TARGET_FILE:sweepls_shared>"
    SLS_CLI_LIB_INSTALL_REL="${CMAKE_INSTALL_LIBDIR}/$<TARGET_FILE_NAME:sweepls_shared>")
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/python/sweepls DESTINATION ${CMAKE_INSTALL_DATADIR}/sweepls/python
        PATTERN __pycache__ EXCLUDE)
