# hil::svh: the Schunk SVH hand driver (binary serial protocol, 921600 baud), its wire format and
# its pty-backed emulator.
#
# An OBJECT library linked into hil_drivers, like hil_rdt: its objects go into libhil_drivers, so
# the driver and the Device base (drivers/device.cpp) live in one archive. Depends on the POSIX
# terminal API and threads only.
add_library(hil_svh OBJECT
  svh_protocol.cpp
  svh_uri.cpp
  svh_hand.cpp
  svh_emulator.cpp
)
add_library(hil::svh ALIAS hil_svh)
target_include_directories(hil_svh PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hil_svh PUBLIC hil::controllers Threads::Threads PRIVATE hil_warnings)
