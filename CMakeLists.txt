cmake_minimum_required(VERSION 3.22)
project(pupilxt VERSION 0.4.0 LANGUAGES CXX)

# Design aid for image-plane beam combiners: layout search, crosstalk simulation, ranking.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
option(PUPILXT_NATIVE "Tune for this CPU (-march=native)" OFF)
option(PUPILXT_LONG_TESTS "Register the long validations with ctest (label 'long')" OFF)
if(PUPILXT_NATIVE)
  add_compile_options(-march=native)
else()
  # x86-64-v2 (SSE4.2, POPCNT) runs on every x86 CI machine; AVX2 paths are picked at run time.
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
    add_compile_options(-march=x86-64-v2 -mtune=generic)
  endif()
endif()
add_compile_options(-Wall -Wextra)
# AddressSanitizer, UndefinedBehaviorSanitizer and LeakSanitizer over the whole tree (.ci/run
# builds such a tree and runs the unit and CLI tests in it; any report fails).
option(PUPILXT_SANITIZE "Build with -fsanitize=address,undefined (and LeakSanitizer)" OFF)
# -O1 (after the build type's -O3, so it wins) and line tables only: the level ASan's own docs
# advise, with the file:line stacks a report needs; the tree compiles about 30 % faster (measured per
# file here: rank.cpp 24.7 s -> 17.4 s, evaluate.cpp 13.2 s -> 10.5 s with clang 14), which CI's time
# needs (issue #21). The Release tree is unchanged: no published number comes from this tree.
if(PUPILXT_SANITIZE)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    set(PUPILXT_SANITIZE_DEBUG -gline-tables-only)
  else()
    set(PUPILXT_SANITIZE_DEBUG -g1)
  endif()
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -O1
                      ${PUPILXT_SANITIZE_DEBUG})
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer builds (PUPILXT_FUZZ, the block at the end): every object is instrumented for coverage.
if(PUPILXT_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(OpenMP REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(doctest REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
pkg_check_modules(CFITSIO IMPORTED_TARGET cfitsio)

# MPI (docs/cluster.md): AUTO builds it in when an MPI library is found (Debian: libopenmpi-dev),
# ON requires it, OFF leaves it out. The same binary runs without mpirun either way.
set(PUPILXT_MPI AUTO CACHE STRING "Build MPI support: AUTO, ON or OFF")
set_property(CACHE PUPILXT_MPI PROPERTY STRINGS AUTO ON OFF)
set(PUPILXT_MPI_BUILT OFF)
if(PUPILXT_MPI STREQUAL "ON")
  find_package(MPI REQUIRED COMPONENTS CXX)
  set(PUPILXT_MPI_BUILT ON)
elseif(PUPILXT_MPI STREQUAL "AUTO")
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(PUPILXT_MPI_BUILT ON)
  else()
    message(STATUS "pupilxt: no MPI library found, MPI support left out (apt-get install libopenmpi-dev openmpi-bin)")
  endif()
elseif(NOT PUPILXT_MPI STREQUAL "OFF")
  message(FATAL_ERROR "PUPILXT_MPI must be AUTO, ON or OFF (got ${PUPILXT_MPI})")
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Precompiled headers for the heavy header-only libraries (nlohmann-json, CLI11, doctest, pybind11):
# each is parsed once per target instead of once per source file, which roughly halves a fresh
# build on two cores. Build time only: the same code is compiled, so no result can move.
option(PUPILXT_PCH "Precompile the third-party headers (build time only)" ON)
function(pupilxt_precompile target)
  if(PUPILXT_PCH)
    target_precompile_headers(${target} PRIVATE ${ARGN})
  endif()
endfunction()
function(pupilxt_precompile_like target model)
  if(PUPILXT_PCH)
    target_precompile_headers(${target} REUSE_FROM ${model})
  endif()
endfunction()
configure_file(src/version.hpp.in ${CMAKE_BINARY_DIR}/generated/pupilxt/version.hpp @ONLY)

# The library: every module folder under src/ except the command line. Installed and exported as
# pupilxt::pupilxt (libpupilxt.a); pupilxt_core is its name inside this project.
file(GLOB_RECURSE PUPILXT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
list(FILTER PUPILXT_CORE_SOURCES EXCLUDE REGEX "/src/cli/")
add_library(pupilxt_core STATIC ${PUPILXT_CORE_SOURCES})
add_library(pupilxt::pupilxt ALIAS pupilxt_core)
set_target_properties(pupilxt_core PROPERTIES OUTPUT_NAME pupilxt EXPORT_NAME pupilxt)
target_include_directories(pupilxt_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_SOURCE_DIR}/src)
# The installed headers need C++20 (defaulted operator== in layout.hpp): a downstream project gets it
# from the package, whatever its compiler's default standard.
target_compile_features(pupilxt_core PUBLIC cxx_std_20)
pupilxt_precompile(pupilxt_core <nlohmann/json.hpp> <functional> <memory> <string> <vector>)
target_link_libraries(pupilxt_core PUBLIC
  OpenMP::OpenMP_CXX Eigen3::Eigen nlohmann_json::nlohmann_json
  PkgConfig::FFTW3F PkgConfig::FFTW3)
if(CFITSIO_FOUND)
  target_link_libraries(pupilxt_core PUBLIC PkgConfig::CFITSIO)
  target_compile_definitions(pupilxt_core PUBLIC PUPILXT_HAVE_CFITSIO=1)
endif()
if(PUPILXT_MPI_BUILT)
  target_link_libraries(pupilxt_core PUBLIC MPI::MPI_CXX)
  target_compile_definitions(pupilxt_core PRIVATE PUPILXT_HAVE_MPI=1)
endif()

# Run-time data (the catalogue, the plot and report scripts), found by the executables relative to
# themselves (src/resources): staged at build time in <build>/share/pupilxt, as an install puts
# them in <prefix>/share/pupilxt beside <prefix>/bin.
set(PUPILXT_STAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/share/pupilxt)
file(GLOB PUPILXT_LAYOUT_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/layouts/*.json)
file(GLOB PUPILXT_ARRAY_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/arrays/*.json)
file(GLOB PUPILXT_SCRIPT_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/scripts/*.py)
set(PUPILXT_STAGED_FILES)
foreach(data_source ${PUPILXT_LAYOUT_FILES} ${PUPILXT_ARRAY_FILES} ${PUPILXT_SCRIPT_FILES})
  file(RELATIVE_PATH data_relative ${CMAKE_SOURCE_DIR} ${data_source})
  get_filename_component(data_folder ${PUPILXT_STAGE_DIR}/${data_relative} DIRECTORY)
  add_custom_command(OUTPUT ${PUPILXT_STAGE_DIR}/${data_relative}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${data_folder}
    COMMAND ${CMAKE_COMMAND} -E copy ${data_source} ${PUPILXT_STAGE_DIR}/${data_relative}
    DEPENDS ${data_source}
    COMMENT "Staging ${data_relative} in share/pupilxt")
  list(APPEND PUPILXT_STAGED_FILES ${PUPILXT_STAGE_DIR}/${data_relative})
endforeach()
# A file deleted from the source tree leaves the stage too (the globs re-run cmake when one goes).
file(GLOB PUPILXT_STAGE_LEFTOVERS ${PUPILXT_STAGE_DIR}/layouts/* ${PUPILXT_STAGE_DIR}/arrays/* ${PUPILXT_STAGE_DIR}/scripts/*)
foreach(staged ${PUPILXT_STAGE_LEFTOVERS})
  if(NOT staged IN_LIST PUPILXT_STAGED_FILES)
    file(REMOVE ${staged})
  endif()
endforeach()
add_custom_target(pupilxt_data ALL DEPENDS ${PUPILXT_STAGED_FILES})

file(GLOB PUPILXT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
add_executable(pupilxt ${PUPILXT_CLI_SOURCES})
target_include_directories(pupilxt PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(pupilxt PRIVATE pupilxt_core CLI11::CLI11)
add_dependencies(pupilxt pupilxt_data)
pupilxt_precompile(pupilxt <CLI/CLI.hpp> <nlohmann/json.hpp> <functional> <memory> <string> <vector>)

# Benchmarks and validation drivers: one executable per tools/*.cpp. They run from the build tree
# and may read the source tree (e.g. ../shared/reference), so they get its path; the library not.
file(GLOB PUPILXT_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/*.cpp)
foreach(tool_source ${PUPILXT_TOOL_SOURCES})
  get_filename_component(tool_name ${tool_source} NAME_WE)
  add_executable(${tool_name} ${tool_source})
  target_link_libraries(${tool_name} PRIVATE pupilxt_core CLI11::CLI11)
  pupilxt_precompile_like(${tool_name} pupilxt)  # the same flags as the command line's
  target_include_directories(${tool_name} PRIVATE ${CMAKE_SOURCE_DIR}/src)  # benchmarks time internal pieces too
  target_compile_definitions(${tool_name} PRIVATE PUPILXT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(${tool_name} pupilxt_data)
endforeach()

# The Python package (python/): the pybind11 module _pupilxt over the library, with the pure-Python
# layer beside it in <build>/python/pupilxt (PYTHONPATH=<build>/python), installed into
# <prefix>/lib/python3.X/dist-packages/pupilxt (on /usr/bin/python3's path). On by default
# when pybind11 is found (Debian: pybind11-dev python3-pybind11).
option(PUPILXT_PYTHON "Build the Python package (pybind11)" ON)
set(PUPILXT_PYTHON_BUILT OFF)
if(PUPILXT_PYTHON)
  if(NOT DEFINED PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(PYTHON_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(pybind11 CONFIG)
  if(pybind11_FOUND)
    set(PUPILXT_PYTHON_BUILT ON)
  else()
    message(STATUS "pupilxt: pybind11 not found, the Python package is skipped (apt-get install pybind11-dev python3-pybind11)")
  endif()
else()
  message(STATUS "pupilxt: PUPILXT_PYTHON is OFF, the Python package is skipped")
endif()
if(PUPILXT_PYTHON_BUILT)
  set_target_properties(pupilxt_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
  set(PUPILXT_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/pupilxt)
  file(GLOB PUPILXT_PYTHON_BINDINGS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/python/src/*.cpp)
  # The result classes' attributes, their docstrings and the pickles' member lists, from the data
  # file python/attributes.json (cmake/attributes.cmake): <build>/generated/python/attributes.inc.
  set(PUPILXT_ATTRIBUTES ${CMAKE_SOURCE_DIR}/python/attributes.json)
  set(PUPILXT_ATTRIBUTES_INC ${CMAKE_BINARY_DIR}/generated/python/attributes.inc)
  add_custom_command(OUTPUT ${PUPILXT_ATTRIBUTES_INC}
    COMMAND ${CMAKE_COMMAND} -DATTRIBUTES=${PUPILXT_ATTRIBUTES} -DOUT=${PUPILXT_ATTRIBUTES_INC}
      -P ${CMAKE_SOURCE_DIR}/cmake/attributes.cmake
    DEPENDS ${PUPILXT_ATTRIBUTES} ${CMAKE_SOURCE_DIR}/cmake/attributes.cmake
    COMMENT "Writing the Python attributes and pickle orders from python/attributes.json")
  pybind11_add_module(_pupilxt ${PUPILXT_PYTHON_BINDINGS} ${PUPILXT_ATTRIBUTES_INC})
  target_include_directories(_pupilxt PRIVATE ${CMAKE_BINARY_DIR}/generated/python)
  target_link_libraries(_pupilxt PRIVATE pupilxt_core)
  pupilxt_precompile(_pupilxt <pybind11/pybind11.h> <pybind11/stl.h> <pybind11/numpy.h> <nlohmann/json.hpp>)
  set_target_properties(_pupilxt PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PUPILXT_PYTHON_DIR})
  file(GLOB PUPILXT_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/python/pupilxt/*.py
    ${CMAKE_SOURCE_DIR}/python/pupilxt/*.pyi ${CMAKE_SOURCE_DIR}/python/pupilxt/py.typed)
  set(PUPILXT_PYTHON_STAGED)
  foreach(python_source ${PUPILXT_PYTHON_FILES} ${PUPILXT_LAYOUT_FILES} ${PUPILXT_ARRAY_FILES})
    get_filename_component(python_name ${python_source} NAME)
    get_filename_component(python_folder ${python_source} DIRECTORY)
    get_filename_component(python_folder ${python_folder} NAME)   # layouts or arrays
    if(python_source MATCHES "\\.json$")
      set(python_target ${PUPILXT_PYTHON_DIR}/${python_folder}/${python_name})
    else()
      set(python_target ${PUPILXT_PYTHON_DIR}/${python_name})
    endif()
    if(python_name STREQUAL "__init__.pyi")
      # The stub with the parameter tables' attributes written in (cmake/stub.cmake).
      add_custom_command(OUTPUT ${python_target}
        COMMAND ${CMAKE_COMMAND} -DPUPILXT=$<TARGET_FILE:pupilxt> -DSTUB_IN=${python_source} -DSTUB_OUT=${python_target}
          -DATTRIBUTES=${PUPILXT_ATTRIBUTES} -P ${CMAKE_SOURCE_DIR}/cmake/stub.cmake
        DEPENDS ${python_source} pupilxt ${CMAKE_SOURCE_DIR}/cmake/stub.cmake ${PUPILXT_ATTRIBUTES}
        COMMENT "Writing the stub ${python_name} in python/pupilxt from the parameter tables and python/attributes.json")
    else()
      add_custom_command(OUTPUT ${python_target}
        COMMAND ${CMAKE_COMMAND} -E copy ${python_source} ${python_target}
        DEPENDS ${python_source}
        COMMENT "Staging ${python_name} in python/pupilxt")
    endif()
    list(APPEND PUPILXT_PYTHON_STAGED ${python_target})
  endforeach()
  add_custom_target(pupilxt_python ALL DEPENDS ${PUPILXT_PYTHON_STAGED})
  add_dependencies(_pupilxt pupilxt_python)
  # lib/python3.X/dist-packages: on Debian's sys.path under both /usr and /usr/local (the
  # version-less lib/python3/dist-packages is searched under /usr only).
  execute_process(COMMAND ${PYTHON_EXECUTABLE} -c "import sys; print('%d.%d' % sys.version_info[:2])"
    OUTPUT_VARIABLE PUPILXT_PYTHON_VERSION OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(PUPILXT_PYTHON_SITE lib/python${PUPILXT_PYTHON_VERSION}/dist-packages CACHE STRING
    "Where cmake --install puts the Python package, relative to the prefix")
  set(PUPILXT_PYTHON_INSTALL_DIR ${PUPILXT_PYTHON_SITE}/pupilxt)
  install(TARGETS _pupilxt LIBRARY DESTINATION ${PUPILXT_PYTHON_INSTALL_DIR})
  set(PUPILXT_PYTHON_INSTALLED ${PUPILXT_PYTHON_FILES})
  list(FILTER PUPILXT_PYTHON_INSTALLED EXCLUDE REGEX "\\.pyi$")
  install(FILES ${PUPILXT_PYTHON_INSTALLED} ${PUPILXT_PYTHON_DIR}/__init__.pyi DESTINATION ${PUPILXT_PYTHON_INSTALL_DIR})
  install(FILES ${PUPILXT_LAYOUT_FILES} DESTINATION ${PUPILXT_PYTHON_INSTALL_DIR}/layouts)
  install(FILES ${PUPILXT_ARRAY_FILES} DESTINATION ${PUPILXT_PYTHON_INSTALL_DIR}/arrays)
endif()

# Install: bin/pupilxt, lib/libpupilxt.a, include/pupilxt/*.hpp (version.hpp included),
# share/pupilxt/{layouts,arrays,scripts} and the CMake package lib/cmake/pupilxt (find_package(pupilxt)).
# bin/ and share/pupilxt are fixed: the executable looks for ../share/pupilxt from its own folder.
install(TARGETS pupilxt RUNTIME DESTINATION bin)
install(TARGETS pupilxt_core EXPORT pupilxtTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/include/pupilxt DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.hpp")
install(FILES ${CMAKE_BINARY_DIR}/generated/pupilxt/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pupilxt)
install(FILES ${PUPILXT_LAYOUT_FILES} DESTINATION share/pupilxt/layouts)
install(FILES ${PUPILXT_ARRAY_FILES} DESTINATION share/pupilxt/arrays)
# The JSON Schemas of the input files (`pupilxt schema`), written by the built program from its
# parameter tables, for editors to check users' files against.
# (Not in the sanitizer and fuzzing trees, which install nothing: there a failing post-build step
# would hide the sanitizer run's own report.)
if(NOT PUPILXT_SANITIZE AND NOT PUPILXT_FUZZ)
  add_custom_command(TARGET pupilxt POST_BUILD COMMAND pupilxt schema --write-all ${CMAKE_BINARY_DIR}/schemas
    COMMENT "pupilxt: the input files' JSON Schemas")
  install(DIRECTORY ${CMAKE_BINARY_DIR}/schemas/ DESTINATION share/pupilxt/schemas)
endif()
install(PROGRAMS ${PUPILXT_SCRIPT_FILES} DESTINATION share/pupilxt/scripts)
set(PUPILXT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/pupilxt)
install(EXPORT pupilxtTargets NAMESPACE pupilxt:: DESTINATION ${PUPILXT_CMAKE_DIR})
set(PUPILXT_CONFIG_MPI ${PUPILXT_MPI_BUILT})
if(CFITSIO_FOUND)
  set(PUPILXT_CONFIG_CFITSIO ON)
else()
  set(PUPILXT_CONFIG_CFITSIO OFF)
endif()
configure_package_config_file(cmake/pupilxtConfig.cmake.in ${CMAKE_BINARY_DIR}/pupilxtConfig.cmake
  INSTALL_DESTINATION ${PUPILXT_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/pupilxtConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/pupilxtConfig.cmake ${CMAKE_BINARY_DIR}/pupilxtConfigVersion.cmake
  DESTINATION ${PUPILXT_CMAKE_DIR})

enable_testing()
file(GLOB PUPILXT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
add_executable(pupilxt_tests ${PUPILXT_TEST_SOURCES})
target_include_directories(pupilxt_tests PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(pupilxt_tests PRIVATE pupilxt_core doctest::doctest)
pupilxt_precompile(pupilxt_tests <doctest/doctest.h> <nlohmann/json.hpp> <cmath> <filesystem> <fstream> <string>)
# main.cpp defines DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN before doctest's header: it must see it first
# (so it is neither precompiled nor merged into a unity batch; the sanitizer tree is a unity build).
set_source_files_properties(${CMAKE_SOURCE_DIR}/tests/main.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON
  SKIP_UNITY_BUILD_INCLUSION ON)
add_dependencies(pupilxt_tests pupilxt_data)
# The test files at -O1 (after the build type's -O3, so it wins): they are checks around library
# calls, and the library, where the work is, keeps its -O3. Measured on this 2-core machine (GCC 12,
# no precompiled headers): their compile 539 -> 273 CPU-s, the unit run 40 -> 64 s, a net ~100 s of
# CI's wall time (issue #21). No published number comes from this binary (the golden numbers are the
# command line's), and without -ffast-math the optimisation level does not change a result.
target_compile_options(pupilxt_tests PRIVATE -O1)
target_compile_definitions(pupilxt_tests PRIVATE
  PUPILXT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PUPILXT_BINARY="$<TARGET_FILE:pupilxt>"
  PUPILXT_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared")
include(${doctest_DIR}/doctest.cmake)
# Tests tagged "long" in their doctest name stay out of the default run.
add_test(NAME unit COMMAND pupilxt_tests --test-case-exclude=*[long]*)
set_tests_properties(unit PROPERTIES LABELS unit)
# The plotting and report tools run on Debian's python3 (python3-matplotlib); the browser test
# skips itself when chromium is absent.
if(EXISTS /usr/bin/python3)
  add_test(NAME plots COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/python/test_plots.py)
  add_test(NAME report_browser COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/python/test_report_browser.py)
  # Numbers do not move: a fixed set of commands against JSON recorded before the core refactor.
  add_test(NAME numbers COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/python/test_numbers.py $<TARGET_FILE:pupilxt>)
  add_test(NAME faults COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/faults/test_faults.py $<TARGET_FILE:pupilxt>)
  set_tests_properties(plots report_browser numbers faults PROPERTIES LABELS unit)
  set_tests_properties(plots PROPERTIES ENVIRONMENT PUPILXT_BINARY=$<TARGET_FILE:pupilxt>)
  # Edited pupilxt documents into plot and report (python3-hypothesis): drawn or one error line.
  add_test(NAME script_inputs COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/python/test_script_inputs.py 20)
  set_tests_properties(script_inputs PROPERTIES LABELS faults TIMEOUT 900 ENVIRONMENT PUPILXT_BINARY=$<TARGET_FILE:pupilxt>)
  # The OIFITS writer against astropy (tests/oifits/check_oifits.py, python3-astropy): a synthetic
  # file written by the unit tests is valid OIFITS 2 and holds the numbers; skipped without astropy.
  if(CFITSIO_FOUND)
    add_test(NAME oifits_check COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/oifits/test_oifits_file.py
      $<TARGET_FILE:pupilxt_tests>)
    set_tests_properties(oifits_check PROPERTIES LABELS unit SKIP_REGULAR_EXPRESSION "skipped: python3-astropy missing")
    # The command line's --oifits against its own --json (evaluate with an observation).
    add_test(NAME oifits_cli COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/oifits/test_cli_oifits.py
      $<TARGET_FILE:pupilxt>)
    set_tests_properties(oifits_cli PROPERTIES LABELS unit SKIP_REGULAR_EXPRESSION "skipped: python3-astropy missing")
    # JMMC oitools' rules (tests/oifits/oitools_rules.py) on every kind of file the tests write,
    # a track across 0 h UT in three channels among them.
    add_test(NAME oifits_rules COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/oifits/test_oitools_rules.py
      $<TARGET_FILE:pupilxt> $<TARGET_FILE:pupilxt_tests>)
    set_tests_properties(oifits_rules PROPERTIES LABELS unit SKIP_REGULAR_EXPRESSION "skipped: python3-astropy missing")
  endif()
endif()
# MPI runs against one process (tests/mpi/test_mpi.py): needs mpirun (Debian: openmpi-bin).
if(PUPILXT_MPI_BUILT AND MPIEXEC_EXECUTABLE AND EXISTS /usr/bin/python3)
  add_test(NAME mpi COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/mpi/test_mpi.py $<TARGET_FILE:pupilxt>
    ${MPIEXEC_EXECUTABLE})
  set_tests_properties(mpi PROPERTIES COST 100 LABELS unit TIMEOUT 600)
  # The Python functions with an mpi4py communicator (python3-mpi4py), against mpirun pupilxt.
  if(PUPILXT_PYTHON_BUILT)
    add_test(NAME python_mpi COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/mpi/test_python_mpi.py
      $<TARGET_FILE:pupilxt> ${MPIEXEC_EXECUTABLE})
    set_tests_properties(python_mpi PROPERTIES LABELS unit TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
  endif()
endif()
# The job-array recipe of docs/cluster.md (split --candidates, share the cache, merge): no MPI.
add_test(NAME job_array COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/mpi/test_job_array.py
  $<TARGET_FILE:pupilxt> ${CMAKE_SOURCE_DIR})
set_tests_properties(job_array PROPERTIES LABELS unit TIMEOUT 600)
# The Python package against the CLI (same numbers, same errors), when the module is built and
# /usr/bin/python3 has pytest and numpy (python3-pytest, python3-numpy).
set(PUPILXT_PYTHON_TESTS OFF)
if(PUPILXT_PYTHON_BUILT)
  execute_process(COMMAND /usr/bin/python3 -c "import pytest, numpy" RESULT_VARIABLE PUPILXT_PYTEST_MISSING
    OUTPUT_QUIET ERROR_QUIET)
  if(PUPILXT_PYTEST_MISSING)
    message(STATUS "pupilxt: /usr/bin/python3 lacks pytest or numpy, the Python package tests are skipped")
  else()
    set(PUPILXT_PYTHON_TESTS ON)
  endif()
endif()
if(PUPILXT_PYTHON_TESTS)
  add_test(NAME python_package COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
    ${CMAKE_SOURCE_DIR}/tests/python/test_package.py)
  set_tests_properties(python_package PROPERTIES LABELS unit TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PUPILXT_BINARY=$<TARGET_FILE:pupilxt>;PUPILXT_BUILD_DIR=${CMAKE_BINARY_DIR};CMAKE=${CMAKE_COMMAND}")
  # A pytest file of tests/python as ctest NAME, against the build tree's package and CLI.
  function(pupilxt_pytest name file)
    add_test(NAME ${name} COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/tests/python/${file})
    set_tests_properties(${name} PROPERTIES LABELS unit TIMEOUT 300
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PUPILXT_BINARY=$<TARGET_FILE:pupilxt>")
  endfunction()
  # The input files' JSON Schemas against the shipped files, the program's readers and the docs'
  # tables (python3-jsonschema).
  add_test(NAME schemas COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/schema/test_schemas.py
    $<TARGET_FILE:pupilxt> ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/python)
  set_tests_properties(schemas PROPERTIES LABELS unit TIMEOUT 300)
  # The floors of docs/architecture.md against every include of src/ and include/ (no arrow up).
  add_test(NAME floors COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/check_floors.py ${CMAKE_SOURCE_DIR})
  set_tests_properties(floors PROPERTIES LABELS unit TIMEOUT 60)
  # The hostile probes of issues #13 and #21 replayed against the binary: every case clean.
  add_test(NAME probe_findings COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/probe_findings.py $<TARGET_FILE:pupilxt>)
  set_tests_properties(probe_findings PROPERTIES LABELS faults TIMEOUT 600)
  # Python values (conversions, pickling, reprs, threads) and the former interpreter crashes.
  pupilxt_pytest(python_values test_python_values.py)
  # The detector from Python: Detector(**fields), total_error's arrays against the CLI, rank with a detector.
  pupilxt_pytest(python_detector test_detector.py)
  # The published-figure and MIRC-X tools at small size (tools/validate_gb2012.py, tools/mircx_limit.py).
  pupilxt_pytest(python_noise_tools test_noise_tools.py)
  if(PUPILXT_LONG_TESTS)
    # The detector's closed form against Buscher 2015 Fig. 5.9 (docs/detector.md): fails beyond 2 %.
    add_test(NAME gb2012_validation COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/validate_gb2012.py)
    set_tests_properties(gb2012_validation PROPERTIES LABELS long TIMEOUT 300
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
  endif()
  # Every public function's arguments swept by hypothesis, 1,000 examples each; a crash of this
  # process fails the test (python3-hypothesis). 1,000 rather than 2,000: the sweep was ctest's
  # critical path (287 s of a 323-s ctest -j2 in the CI rehearsal, issue #21); a deeper sweep is
  # `python3 tests/python/sweep_arguments.py 5000` by hand (derandomized: the same examples each run).
  add_test(NAME python_sweep COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/python/sweep_arguments.py 1000)
  # COST: the longest test is started first under ctest -j2 even without a previous run's timings
  # (a fresh clone, CI), so it runs beside the others instead of alone at the end.
  set_tests_properties(python_sweep PROPERTIES COST 1000 LABELS unit TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python" WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/sweep)
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/sweep)
  # The tutorial notebook run headless (nbclient, ipykernel), its outputs checked.
  add_test(NAME python_tutorial COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/python/test_tutorial.py
    ${CMAKE_SOURCE_DIR}/examples/tutorial.ipynb)
  set_tests_properties(python_tutorial PROPERTIES LABELS unit TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PUPILXT_BINARY=$<TARGET_FILE:pupilxt>")
  # numpydoc docstrings with units on every public function, class and attribute (python3-numpydoc).
  pupilxt_pytest(python_docstrings test_docstrings.py)
  # mypy on examples/ against the stubs (Debian mypy).
  add_test(NAME python_mypy COMMAND bash ${CMAKE_SOURCE_DIR}/tests/python/test_mypy.sh ${CMAKE_BINARY_DIR}
    ${CMAKE_SOURCE_DIR})
  set_tests_properties(python_mypy PROPERTIES LABELS unit TIMEOUT 300)
  # pip install --no-build-isolation into a fresh venv, and the wheel into a second (offline).
  foreach(pip_mode install wheel)
    add_test(NAME python_pip_${pip_mode} COMMAND bash ${CMAKE_SOURCE_DIR}/tests/python/test_pip_install.sh
      ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} ${pip_mode})
    set_tests_properties(python_pip_${pip_mode} PROPERTIES LABELS unit TIMEOUT 600 RUN_SERIAL ON
      ENVIRONMENT CMAKE=${CMAKE_COMMAND})
  endforeach()
  # The example at its CI size (16 px, 8 realisations, no cache): it runs, writes its PNGs and
  # (--check) reads them back: each present, of plausible size, not one uniform colour.
  add_test(NAME python_example COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/examples/design_six_beams.py
    --small --check --out ${CMAKE_BINARY_DIR}/example-output)
  set_tests_properties(python_example PROPERTIES LABELS unit TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
endif()
# Install into a temporary prefix, move it, run the installed binary and build a downstream
# project against the installed package (tests/install/test_install.sh).
add_test(NAME install COMMAND bash ${CMAKE_SOURCE_DIR}/tests/install/test_install.sh
  ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} ${CMAKE_CXX_COMPILER})
set_tests_properties(install PROPERTIES LABELS unit TIMEOUT 300 ENVIRONMENT CMAKE=${CMAKE_COMMAND})
if(PUPILXT_LONG_TESTS)
  add_test(NAME long COMMAND pupilxt_tests --test-case=*[long]*)
  set_tests_properties(long PROPERTIES LABELS long)
  # The detector's noise against Gordon & Buscher's closed forms (docs/detector.md).
  add_test(NAME noise_validation COMMAND validate_noise)
  set_tests_properties(noise_validation PROPERTIES LABELS long)
  # The closure phase's breakdown by leak against the full simulation (docs/evaluate.md).
  add_test(NAME closure_breakdown_validation COMMAND validate_closure_breakdown)
  set_tests_properties(closure_breakdown_validation PROPERTIES LABELS long)
endif()

# libFuzzer harnesses, one per input surface (tests/fuzz/fuzz_<surface>.cpp; tools/fuzz.sh runs
# them): clang only, with the whole tree under ASan + UBSan + LSan (PUPILXT_SANITIZE=ON) and
# coverage-instrumented. `cmake --build B --target pupilxt_fuzz` builds the harnesses alone.
option(PUPILXT_FUZZ "Build the libFuzzer harnesses in tests/fuzz (clang, needs PUPILXT_SANITIZE=ON)" OFF)
if(PUPILXT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PUPILXT_FUZZ=ON needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: "
                        "CC=clang CXX=clang++ cmake -S . -B build-fuzz -DPUPILXT_FUZZ=ON -DPUPILXT_SANITIZE=ON "
                        "(Debian: apt-get install clang libclang-rt-14-dev libomp-14-dev)")
  endif()
  if(NOT PUPILXT_SANITIZE)
    message(FATAL_ERROR "PUPILXT_FUZZ=ON needs -DPUPILXT_SANITIZE=ON (the harnesses report ASan/UBSan/LSan findings)")
  endif()
  file(GLOB PUPILXT_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz_*.cpp)
  add_custom_target(pupilxt_fuzz)
  foreach(fuzz_source ${PUPILXT_FUZZ_SOURCES})
    get_filename_component(fuzz_name ${fuzz_source} NAME_WE)
    add_executable(${fuzz_name} ${fuzz_source})
    target_include_directories(${fuzz_name} PRIVATE ${CMAKE_SOURCE_DIR}/src)
    target_link_libraries(${fuzz_name} PRIVATE pupilxt_core)
    target_compile_definitions(${fuzz_name} PRIVATE PUPILXT_FUZZ_LAYOUTS="${CMAKE_SOURCE_DIR}/layouts")
    target_link_options(${fuzz_name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(${fuzz_name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
    add_dependencies(pupilxt_fuzz ${fuzz_name})
  endforeach()
endif()
