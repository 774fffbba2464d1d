# Every tests/*_test.cpp is one GoogleTest executable registered with CTest; a file named
# *_alloc_test.cpp also links the counting allocator (tests/support/alloc_counter.cpp).
# tests/bench/*_bench.cpp are Google Benchmark programs (run by hand or by scripts/bench.sh;
# CTest runs each once with a tiny --benchmark_min_time as a smoke test, never for timing).
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(hil_test_support INTERFACE)
target_include_directories(hil_test_support INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(hil_test_support INTERFACE
  HIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(hil_test_support INTERFACE hil::cli GTest::gtest GTest::gtest_main
  hil_warnings)

add_library(hil_alloc_counter STATIC support/alloc_counter.cpp)
target_include_directories(hil_alloc_counter PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hil_alloc_counter PRIVATE hil_warnings)

# Stand-ins for the vendor SDKs that are not in Debian (libfranka 0.9, SGCore): API-shaped
# headers under support/*_shim/ backed by the simulated devices. Only the tests named fci_* and
# senseglove_* see them, and those tests link hil::sim, not hil::cli, so that on a machine
# with the real SDK (where hil::bench links it) no test binary holds both.
add_library(hil_test_support_drivers INTERFACE)
target_include_directories(hil_test_support_drivers INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(hil_test_support_drivers INTERFACE
  HIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(hil_test_support_drivers INTERFACE hil::sim GTest::gtest GTest::gtest_main
  hil_warnings)

# The libfranka stand-in is in-process for an address a test registered a simulated robot at,
# else it speaks FCI protocol 5 over loopback (support/franka_shim/wire_robot.hpp) and loads the
# served model library with dlopen.
add_library(hil_franka_shim STATIC support/franka_shim/franka_shim.cpp
  support/franka_shim/franka_wire.cpp)
target_include_directories(hil_franka_shim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support/franka_shim
  ${PROJECT_SOURCE_DIR})
target_link_libraries(hil_franka_shim PUBLIC hil::sim Threads::Threads ${CMAKE_DL_LIBS}
  PRIVATE hil_warnings)

add_library(hil_sgcore_shim STATIC support/sgcore_shim/sgcore_shim.cpp)
target_include_directories(hil_sgcore_shim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support/sgcore_shim
  ${PROJECT_SOURCE_DIR})
target_link_libraries(hil_sgcore_shim PUBLIC hil::sim hil::runtime Threads::Threads PRIVATE hil_warnings)

# The sanitizer build: LeakSanitizer reports leaks inside system libraries too; the ones we
# cannot fix are suppressed, each with its reason, in sanitizers/lsan.supp.
set(sanitizer_env "")
if(HIL_SANITIZE)
  set(sanitizer_env ENVIRONMENT
      "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/lsan.supp")
endif()

# Tests that need nothing but the controllers (and the runtime's buffers), or nothing but the
# drivers: linked lean (below), they are the sanitizer builds' cheap subset.
set(HIL_LEAN_CONTROLLER_TESTS runtime_buffers_test arm_model_threads_test arm_model_test
    avatar_arm_controller_test operator_arm_controller_test filters_test hand_mapping_test
    limit_avoidance_test ft_calibration_test)
set(HIL_LEAN_DRIVER_TESTS rdt_protocol_test svh_protocol_test smp_protocol_test device_uri_test
    rdt_ft_sensor_test svh_hand_test smp_hand_test)

file(GLOB HIL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src IN LISTS HIL_TEST_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  if((HIL_SANITIZE OR HIL_TSAN) AND name MATCHES "_alloc_test$")
    continue()
  endif()
  if(name MATCHES "^engine_realtime_" AND NOT name STREQUAL "engine_realtime_glove_test"
     AND HIL_HAVE_FRANKA)
    continue()  # links the libfranka stand-in, which would clash with the real library
  endif()
  if(name STREQUAL "fci_wire_test" AND HIL_HAVE_FRANKA)
    continue()  # the stand-in beside the FCI server's library, which links the real driver
  endif()
  if((name STREQUAL "engine_realtime_glove_test" OR name STREQUAL "engine_realtime_threads_test")
     AND HIL_HAVE_SGCORE)
    continue()  # links the SGCore stand-in, which would clash with the real SDK
  endif()
  add_executable(${name} ${src})
  if(name IN_LIST HIL_LEAN_CONTROLLER_TESTS)
    # Lean: only what they test, so the sanitizer builds (scripts/tsan.sh, scripts/asan.sh, in
    # CI) compile the controllers and nothing above them.
    target_link_libraries(${name} PRIVATE hil::runtime hil::controllers GTest::gtest
                          GTest::gtest_main hil_warnings)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE HIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  elseif(name IN_LIST HIL_LEAN_DRIVER_TESTS)
    # The drivers (and their wire emulators) alone, for the same reason.
    target_link_libraries(${name} PRIVATE hil::drivers GTest::gtest GTest::gtest_main
                          hil_warnings)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE HIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  elseif(name MATCHES "^link_udp_")
    # The UDP link alone (hil::link and libsodium, which the crypto test calls directly to
    # check the layout independently of our sealing code).
    target_link_libraries(${name} PRIVATE hil::link PkgConfig::SODIUM GTest::gtest
                          GTest::gtest_main hil_warnings)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE HIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  elseif(name STREQUAL "engine_realtime_glove_test")
    # The engine with the SenseGlove driver over the SGCore stand-in.
    target_link_libraries(${name} PRIVATE hil_test_support hil_sgcore_shim)
  elseif(name MATCHES "^engine_realtime_")
    # The engine with the FCI driver over the libfranka stand-in (hil::cli plus the shim).
    target_link_libraries(${name} PRIVATE hil_test_support hil_franka_shim)
    if(name STREQUAL "engine_realtime_threads_test")
      target_link_libraries(${name} PRIVATE hil_sgcore_shim)  # the operator station's gloves
    endif()
    if(name STREQUAL "engine_realtime_station_test")
      # The station's hardware in a `hil emulate --station` child process.
      target_compile_definitions(${name} PRIVATE HIL_EXECUTABLE="$<TARGET_FILE:hil>")
      add_dependencies(${name} hil)
    endif()
  elseif(name STREQUAL "fci_wire_test")
    # The driver over the wire-backed stand-in against the FCI server (hil::devices).
    target_link_libraries(${name} PRIVATE hil_test_support_drivers hil_franka_shim hil::devices)
  elseif(name MATCHES "^fci_")
    target_link_libraries(${name} PRIVATE hil_test_support_drivers hil_franka_shim)
    if(name STREQUAL "fci_arm_bench_test")
      target_link_libraries(${name} PRIVATE hil_arm_bench)  # the routine, without the real drivers
    endif()
  elseif(name MATCHES "^senseglove_")
    target_link_libraries(${name} PRIVATE hil_test_support_drivers hil_sgcore_shim)
    if(name STREQUAL "senseglove_bench_test")
      target_link_libraries(${name} PRIVATE hil_glove_bench)  # the routine, without the driver
    endif()
  else()
    target_link_libraries(${name} PRIVATE hil_test_support)
  endif()
  if(name MATCHES "_alloc_test$")
    # Whole archive so the malloc/operator new replacements are linked even though nothing
    # references them by name.
    target_link_libraries(${name} PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,hil_alloc_counter>")
  endif()
  set(locks "")
  set(label unit)
  if(name STREQUAL "engine_emulation_test")
    set(locks RESOURCE_LOCK emulated_scenario_ports)
  elseif(name MATCHES "^engine_realtime_" OR name STREQUAL "served_fci_test"
         OR name STREQUAL "fci_wire_test" OR name STREQUAL "engine_station_threads_test")
    # Real time on the wall clock: a test beside it on a 2-core machine steals its deadlines
    # (served_fci_test: a client that answers each 1 ms state before the next step). Label
    # `realtime`: scripts/test.sh runs these when nothing else runs, not even a build.
    set(locks RUN_SERIAL TRUE)
    set(label realtime)
    if(name STREQUAL "engine_realtime_threads_test")
      # The longest (about a minute): scripts/test.sh runs it once, in the TSan build (the
      # same assertions, on a slower program), so CTest's run of it is for users (`-L tsan_run`).
      set(label tsan_run)
    endif()
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       PROPERTIES LABELS ${label} ${locks} ${sanitizer_env} DISCOVERY_TIMEOUT 60)
endforeach()

# Shell-level tests of the hil command (exit codes, --help, --version).
file(GLOB HIL_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
foreach(script IN LISTS HIL_CLI_TESTS)
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli.${name} COMMAND bash ${script} $<TARGET_FILE:hil>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.${name} PROPERTIES LABELS cli ${sanitizer_env})
endforeach()
# These install and read tests/mcap/node_modules (npm ci replaces the folder): never at once.
set_tests_properties(cli.mcap_reader cli.mcap_run PROPERTIES RESOURCE_LOCK mcap_node_modules)
# mcap_scene also runs an emulated wrist sensor on its fixed loopback port (30152), in real time.
set_tests_properties(cli.mcap_scene PROPERTIES RESOURCE_LOCK
                     "emulated_scenario_ports;mcap_node_modules" RUN_SERIAL TRUE LABELS realtime)
# scenarios/emulated put their emulators on fixed loopback UDP ports (30151, 30152): the tests
# that run those scenarios must not run at once, or one of them finds its port taken. This one
# also reads tests/mcap/node_modules.
set_tests_properties(cli.emulated_scenarios PROPERTIES RESOURCE_LOCK
                     "emulated_scenario_ports;mcap_node_modules")
# hil bench runs the real drivers against emulator threads with the drivers' 100 ms no-reply
# timeout on the wall clock; next to another test on a 2-core machine the emulator thread can
# be starved that long (seen: 51 cycles reported disconnected). It runs alone.
set_tests_properties(cli.bench PROPERTIES RUN_SERIAL TRUE LABELS realtime)
# Two station processes in real time, each with a 1 kHz world loop and a 20 ms staleness limit.
set_tests_properties(cli.station cli.udp_scenarios PROPERTIES RUN_SERIAL TRUE LABELS realtime)
# A hostile party on loopback between two `hil station` processes: the relay and the test.
add_executable(link_hostile_relay tools/link_hostile_relay.cpp)
target_link_libraries(link_hostile_relay PRIVATE hil::link hil_warnings)
target_include_directories(link_hostile_relay PRIVATE ${PROJECT_SOURCE_DIR})
add_test(NAME cli.station_hostile
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/station_hostile.sh $<TARGET_FILE:hil>
                 $<TARGET_FILE:link_hostile_relay>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.station_hostile PROPERTIES LABELS realtime RUN_SERIAL TRUE ${sanitizer_env})
# The same drivers against `hil emulate` in another process, whose 1 kHz world must not be
# starved either.
set_tests_properties(cli.emulate PROPERTIES RUN_SERIAL TRUE TIMEOUT 900 LABELS realtime)
# The avatar station's fixed addresses (127.0.0.2/3: TCP 1337, UDP 49152), shared with
# engine_realtime_station_test (RUN_SERIAL too, as every engine_realtime_ test).
set_tests_properties(cli.emulate_station PROPERTIES RUN_SERIAL TRUE LABELS realtime)

if(HIL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB HIL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cpp)
  foreach(src IN LISTS HIL_BENCH_SOURCES)
    get_filename_component(name ${src} NAME_WE)
    if(name STREQUAL "realtime_bench" AND HIL_HAVE_FRANKA)
      continue()  # links the libfranka stand-in, which would clash with the real library
    endif()
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE hil::cli benchmark::benchmark hil_warnings)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE HIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    if(name STREQUAL "realtime_bench")
      target_link_libraries(${name} PRIVATE hil_franka_shim)
    endif()
    add_test(NAME bench_smoke.${name}
             COMMAND ${name} --benchmark_min_time=0.001 --benchmark_repetitions=1
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(bench_smoke.${name} PROPERTIES LABELS bench_smoke)
    if(name STREQUAL "realtime_bench")
      set_tests_properties(bench_smoke.${name} PROPERTIES RUN_SERIAL TRUE LABELS realtime)
    endif()
  endforeach()
endif()

# ---- recorder (hil/record): sample writer for the official-reader check -------------------
# record_sample_writer writes a known MCAP file; tests/cli/mcap_reader.sh reads it back with
# @mcap/core (tests/mcap/check.mjs). It sees the generated version header for "hil <version>".
add_executable(record_sample_writer mcap/record_sample_writer.cpp)
target_link_libraries(record_sample_writer PRIVATE hil::cli hil_warnings)
target_include_directories(record_sample_writer PRIVATE ${PROJECT_BINARY_DIR}/hil/generated)
# ---- end recorder ---------------------------------------------------------------------------
