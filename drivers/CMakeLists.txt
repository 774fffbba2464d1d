# hil::drivers: the driver interfaces (one abstract class per device kind), the real drivers,
# their wire-level emulators and the Bullet-simulated devices.
add_library(hil_drivers
  device.cpp
  arm.cpp
  device_uri.cpp
  fci/fci_uri.cpp
  senseglove/senseglove_uri.cpp
)
add_library(hil::drivers ALIAS hil_drivers)
target_include_directories(hil_drivers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hil_drivers PUBLIC hil::controllers PRIVATE hil_warnings)
add_subdirectory(sim)
add_subdirectory(rdt)
target_link_libraries(hil_drivers PUBLIC hil_rdt)
add_subdirectory(svh)
target_link_libraries(hil_drivers PUBLIC hil_svh)
add_subdirectory(smp)
target_link_libraries(hil_drivers PUBLIC hil_smp)
add_subdirectory(fci)
set(HIL_HAVE_FRANKA ${HIL_HAVE_FRANKA} PARENT_SCOPE)
add_subdirectory(senseglove)
set(HIL_HAVE_SGCORE ${HIL_HAVE_SGCORE} PARENT_SCOPE)
