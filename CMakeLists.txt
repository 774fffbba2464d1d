cmake_minimum_required(VERSION 3.25)
project(hil VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Hardware-in-the-loop bench for bimanual force-feedback telemanipulation")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(HIL_STRICT "Treat warnings as errors (on in CI)" OFF)
option(HIL_BUILD_TESTS "Build the test suite" ON)
option(HIL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(HIL_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HIL_TSAN "Build everything with ThreadSanitizer (the threaded tests: scripts/tsan.sh)" OFF)
option(HIL_FUZZ "Build the libFuzzer targets of tests/fuzz/ (clang only; scripts/fuzz.sh)" OFF)
if(HIL_SANITIZE AND HIL_TSAN)
  message(FATAL_ERROR "HIL_SANITIZE and HIL_TSAN cannot be combined (ASan and TSan exclude each other)")
endif()
if(HIL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HIL_FUZZ=ON needs clang's libFuzzer, but the C++ compiler is "
                        "${CMAKE_CXX_COMPILER_ID} (${CMAKE_CXX_COMPILER}); configure a separate "
                        "build directory with -DCMAKE_CXX_COMPILER=clang++-14 (scripts/fuzz.sh)")
  endif()
  if(HIL_TSAN)
    message(FATAL_ERROR "HIL_FUZZ brings ASan + UBSan, which exclude TSan; leave HIL_TSAN off")
  endif()
  # With HIL_SANITIZE too (scripts/asan.sh) everything is already under ASan + UBSan; the
  # fuzz targets add libFuzzer's coverage and driver on top.
  # tests/fuzz/CMakeLists.txt instruments the parsers' sources and links the targets.
endif()
if(HIL_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

if(HIL_SANITIZE)
  # The counting allocator of the *_alloc_test binaries replaces malloc and cannot coexist with
  # ASan's; tests/CMakeLists.txt leaves those binaries out of a sanitized build.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for our own targets only (never for the Debian headers we include).
add_library(hil_warnings INTERFACE)
target_compile_options(hil_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wdouble-promotion -Wimplicit-fallthrough
  $<$<BOOL:${HIL_STRICT}>:-Werror>)

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# The one place where a repository path is compiled in: tests and the hil command find fixtures
# relative to the source tree unless HIL_FIXTURES_DIR says otherwise at run time.
set(HIL_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")

add_subdirectory(controllers)
add_subdirectory(drivers)
add_subdirectory(hil)

if(HIL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HIL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
