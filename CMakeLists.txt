cmake_minimum_required(VERSION 3.22)
project(pupilxt VERSION 0.2.0 LANGUAGES CXX)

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

find_package(OpenMP REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(doctest REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
pkg_check_modules(CFITSIO IMPORTED_TARGET cfitsio)

configure_file(src/version.hpp.in ${CMAKE_BINARY_DIR}/generated/pupilxt/version.hpp @ONLY)

# The library: every module folder under src/ except the command line.
file(GLOB_RECURSE PUPILXT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
list(FILTER PUPILXT_CORE_SOURCES EXCLUDE REGEX "/src/cli/")
add_library(pupilxt_core STATIC ${PUPILXT_CORE_SOURCES})
target_include_directories(pupilxt_core
  PUBLIC ${CMAKE_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/generated
  PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(pupilxt_core PUBLIC
  OpenMP::OpenMP_CXX Eigen3::Eigen nlohmann_json::nlohmann_json
  PkgConfig::FFTW3F PkgConfig::FFTW3 fftw3f_threads fftw3_threads)
if(CFITSIO_FOUND)
  target_link_libraries(pupilxt_core PUBLIC PkgConfig::CFITSIO)
  target_compile_definitions(pupilxt_core PUBLIC PUPILXT_HAVE_CFITSIO=1)
endif()
target_compile_definitions(pupilxt_core PUBLIC
  PUPILXT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

file(GLOB PUPILXT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
add_executable(pupilxt ${PUPILXT_CLI_SOURCES})
target_include_directories(pupilxt PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(pupilxt PRIVATE pupilxt_core CLI11::CLI11)

# Benchmarks and validation drivers: one executable per tools/*.cpp.
file(GLOB PUPILXT_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/*.cpp)
foreach(tool_source ${PUPILXT_TOOL_SOURCES})
  get_filename_component(tool_name ${tool_source} NAME_WE)
  add_executable(${tool_name} ${tool_source})
  target_link_libraries(${tool_name} PRIVATE pupilxt_core CLI11::CLI11)
endforeach()

enable_testing()
file(GLOB PUPILXT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
add_executable(pupilxt_tests ${PUPILXT_TEST_SOURCES})
target_include_directories(pupilxt_tests PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(pupilxt_tests PRIVATE pupilxt_core doctest::doctest)
target_compile_definitions(pupilxt_tests PRIVATE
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
  set_tests_properties(plots report_browser PROPERTIES LABELS unit)
endif()
if(PUPILXT_LONG_TESTS)
  add_test(NAME long COMMAND pupilxt_tests --test-case=*[long]*)
  set_tests_properties(long PROPERTIES LABELS long)
endif()
