# hil::senseglove: the SenseGlove DK1 driver over SGCore's v1.x C++ API
# (drivers/senseglove/senseglove.hpp), built only where CMake finds SGCore's headers and
# library. SGCore ships as binaries in SenseGlove's SenseGlove-API repository (Core/SGCoreCpp:
# incl/ and lib/<platform>/); point CMake at that folder with -DSGCORE_ROOT=<.../SGCoreCpp>.
#
# senseglove_uri.cpp (URI, serial permission check) needs no SGCore and is part of hil_drivers
# always; the tests compile the same driver template against an API-shaped stand-in for SGCore
# (tests/support/sgcore_shim/).
set(SGCORE_ROOT "" CACHE PATH "SGCore's Core/SGCoreCpp folder (headers in incl/, library in lib/)")
find_path(SGCORE_INCLUDE_DIR NAMES SenseGlove.h DeviceList.h
          HINTS ${SGCORE_ROOT}/incl ${SGCORE_ROOT}/include NO_CACHE)
find_library(SGCORE_LIBRARY NAMES SGCoreCpp
             HINTS ${SGCORE_ROOT}/lib/linux/Release ${SGCORE_ROOT}/lib/linux ${SGCORE_ROOT}/lib
             NO_CACHE)
if(SGCORE_INCLUDE_DIR AND SGCORE_LIBRARY)
  add_library(hil_senseglove STATIC senseglove.cpp)
  add_library(hil::senseglove ALIAS hil_senseglove)
  target_include_directories(hil_senseglove PUBLIC ${PROJECT_SOURCE_DIR})
  target_include_directories(hil_senseglove SYSTEM PUBLIC ${SGCORE_INCLUDE_DIR})
  target_link_libraries(hil_senseglove PUBLIC hil::drivers ${SGCORE_LIBRARY} Threads::Threads
                        PRIVATE hil_warnings)
  target_compile_definitions(hil_senseglove PUBLIC HIL_HAVE_SGCORE=1)
  set(HIL_HAVE_SGCORE ON PARENT_SCOPE)
  message(STATUS "SenseGlove driver: building against SGCore (${SGCORE_LIBRARY})")
else()
  set(HIL_HAVE_SGCORE OFF PARENT_SCOPE)
  message(STATUS "SenseGlove driver: skipped (SGCore not found; set -DSGCORE_ROOT=... to build "
                 "it); senseglove:// devices are refused with a message saying so")
endif()
