# libFuzzer targets (HIL_FUZZ=ON, clang only; scripts/fuzz.sh configures build-fuzz/ and runs
# them). The scenario parser asks the device registry, which reaches every driver, emulator and
# the simulation, so the targets link those libraries; but only the sources the fuzzers explore
# (the parsers, and the targets themselves) are compiled with coverage instrumentation, ASan and
# UBSan. The rest is compiled as the build type says (scripts/fuzz.sh: -O0, the fastest build),
# uninstrumented: it is linked, not fuzzed.
set(HIL_FUZZ_FLAGS -O1 -gline-tables-only -fno-omit-frame-pointer
    -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
set(HIL_FUZZ_TARGETS)

# The parsers: each source's property is set in the directory of the target that compiles it.
function(hil_fuzz_instrument dir)
  list(TRANSFORM ARGN PREPEND ${PROJECT_SOURCE_DIR}/${dir}/)
  set_property(SOURCE ${ARGN} DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}
               APPEND PROPERTY COMPILE_OPTIONS ${HIL_FUZZ_FLAGS})
endfunction()
hil_fuzz_instrument(drivers device_uri.cpp fci/fci_uri.cpp senseglove/senseglove_uri.cpp)
hil_fuzz_instrument(drivers/rdt rdt_protocol.cpp)
hil_fuzz_instrument(drivers/svh svh_protocol.cpp svh_uri.cpp)
hil_fuzz_instrument(drivers/smp smp_protocol.cpp)
hil_fuzz_instrument(drivers/sim world_file.cpp)
hil_fuzz_instrument(hil devices/registry.cpp devices/fci_wire.cpp calibration/calibration_file.cpp
  scenario/scenario.cpp scenario/signals.cpp scenario/parser.cpp scenario/yaml_reader.cpp
  scenario/parser_stations.cpp scenario/parser_operator.cpp scenario/parser_events.cpp
  scenario/parser_criteria.cpp)

function(hil_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE ${HIL_FUZZ_FLAGS})
  target_link_libraries(${name} PRIVATE ${ARGN} hil_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set(HIL_FUZZ_TARGETS ${HIL_FUZZ_TARGETS} ${name} PARENT_SCOPE)
endfunction()

hil_fuzz_target(rdt_fuzz hil::drivers)
hil_fuzz_target(svh_fuzz hil::drivers)
hil_fuzz_target(smp_fuzz hil::drivers)
hil_fuzz_target(fci_fuzz hil::devices)
hil_fuzz_target(scenario_fuzz hil::scenario)
hil_fuzz_target(uri_fuzz hil::devices)
hil_fuzz_target(calibration_fuzz hil::calibration)
hil_fuzz_target(world_fuzz hil::sim)
# Relative URDF paths in the inputs resolve here, where the seeds' ../urdf/ files are.
target_compile_definitions(world_fuzz PRIVATE
  HIL_FUZZ_WORLD_DIR="${PROJECT_SOURCE_DIR}/fixtures/worlds")
# The link's two decoders only: hil::link would also build the endpoint, the key files and the
# runtime for nothing.
hil_fuzz_target(link_udp_fuzz Eigen3::Eigen PkgConfig::SODIUM)
target_sources(link_udp_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/hil/link/udp_crypto.cpp
                                     ${PROJECT_SOURCE_DIR}/hil/link/udp_wire.cpp)
target_include_directories(link_udp_fuzz PRIVATE ${PROJECT_SOURCE_DIR})

# `cmake --build build-fuzz --target fuzz` builds them all.
add_custom_target(fuzz DEPENDS ${HIL_FUZZ_TARGETS})
