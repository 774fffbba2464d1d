# hil::rdt: the OnRobot HEX-E / ATI Net F/T RDT driver (UDP), its wire format and its emulator.
#
# An OBJECT library linked into hil_drivers: its objects go into libhil_drivers, so the driver
# and the Device base it derives from (drivers/device.cpp) live in one archive and no link order
# or cycle between two static libraries arises. Depends on the OS socket API and threads only.
add_library(hil_rdt OBJECT
  rdt_protocol.cpp
  rdt_ft_sensor.cpp
  rdt_emulator.cpp
)
add_library(hil::rdt ALIAS hil_rdt)
target_include_directories(hil_rdt PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hil_rdt PUBLIC hil::controllers Threads::Threads PRIVATE hil_warnings)
