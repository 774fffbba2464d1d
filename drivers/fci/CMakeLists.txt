# hil::fci: the FCI arm driver over libfranka 0.9 (drivers/fci/fci_arm.hpp), built only where
# CMake finds libfranka 0.9 (not packaged in Debian: build it from source and point CMake at it,
# e.g. -DFranka_DIR=<libfranka build or install>/lib/cmake/Franka).
#
# fci_uri.cpp needs no libfranka and is part of hil_drivers always (drivers/CMakeLists.txt), so
# fci:// URIs are validated everywhere. The tests compile the same driver template against an
# API-shaped stand-in for libfranka (tests/support/franka_shim/), whatever is found here.
find_package(Franka 0.9 QUIET)
if(Franka_FOUND AND Franka_VERSION VERSION_LESS 0.10)
  add_library(hil_fci STATIC fci_arm.cpp)
  add_library(hil::fci ALIAS hil_fci)
  target_include_directories(hil_fci PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(hil_fci PUBLIC hil::drivers Franka::Franka PRIVATE hil_warnings)
  target_compile_definitions(hil_fci PUBLIC HIL_HAVE_FRANKA=1)
  set(HIL_HAVE_FRANKA ON PARENT_SCOPE)
  message(STATUS "FCI arm driver: building against libfranka ${Franka_VERSION} (${Franka_DIR})")
elseif(Franka_FOUND)
  set(HIL_HAVE_FRANKA OFF PARENT_SCOPE)
  message(STATUS "FCI arm driver: skipped; found libfranka ${Franka_VERSION}, but the Panda needs "
                 "0.9.x (0.10 and later are FR3-only)")
else()
  set(HIL_HAVE_FRANKA OFF PARENT_SCOPE)
  message(STATUS "FCI arm driver: skipped (libfranka 0.9 not found; set -DFranka_DIR=... to "
                 "build it); fci:// devices are refused with a message saying so")
endif()
