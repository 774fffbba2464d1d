# hil::smp: hands made of Schunk SMP modules on a CAN bus (the SIH on this bench): the SMP wire
# format, the CAN transport seam (CAN_RAW socket or a SOCK_SEQPACKET socket pair), the driver
# and its module-side emulator.
#
# An OBJECT library linked into hil_drivers, like hil_rdt and hil_svh: its objects go into
# libhil_drivers with the Device base. Depends on the socket API and threads only.
add_library(hil_smp OBJECT
  smp_protocol.cpp
  can_transport.cpp
  smp_hand.cpp
  smp_emulator.cpp
)
add_library(hil::smp ALIAS hil_smp)
target_include_directories(hil_smp PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hil_smp PUBLIC hil::controllers Threads::Threads PRIVATE hil_warnings)
