# hil/: one target per job, each linking only the ones below it (tests/cli/layering.sh checks
# that no file includes from a target above its own):
#
#   hil::util      text helpers (UTF-8, numbers, atomic files)                      util/
#   hil::runtime   clocks and loops (lockstep clock, absolute-deadline pacer, RNG)  runtime/
#   hil::bench     the one-device bench routines of `hil bench`                     bench/
#   hil::devices   the device registry, the simulation-backed wire emulators and    devices/
#                  the standalone ones of `hil emulate`
#   hil::calibration  the F/T calibration routine, runner and file                  calibration/
#   hil::scenario  the scenario model, parser and signal table                      scenario/
#   hil::record    MCAP writer and signal recorder                                  record/
#   hil::link      the link over authenticated UDP (wire layout, libsodium AEAD,    link/udp_*
#                  replay window, clock estimator, key files, the endpoint); the
#                  in-process link and the messages are headers the engine includes
#   hil::engine    the bench of a scenario, stations, actions, criteria, the loop   engine/, link/
#   hil::report    JUnit, JSON, summary, report pages and the renderer              report/, render/
#   hil::cli       the hil command: run (batch, shards), check, signals, inspect,   cli/
#                  emulate
#
# The engine knows reports only through RunObserver (engine/run_observer.hpp).

function(hil_library name alias)
  add_library(${name} ${ARGN})
  add_library(hil::${alias} ALIAS ${name})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE hil_warnings)
endfunction()

configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/hil/version.hpp @ONLY)

hil_library(hil_util util util/text.cpp)

hil_library(hil_runtime runtime runtime/sim_clock.cpp runtime/pacer.cpp runtime/realtime_config.cpp)
target_link_libraries(hil_runtime PUBLIC hil::controllers Threads::Threads)

# The arm bench routine (hil/bench/arm_bench.hpp) on its own: it needs only the driver
# interfaces, so the tests that compile the FCI driver against the libfranka stand-in (which
# must not link the real driver) can run the very routine `hil bench fci://` runs.
add_library(hil_arm_bench STATIC bench/arm_bench.cpp)
target_include_directories(hil_arm_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hil_arm_bench PUBLIC hil::drivers hil::util PRIVATE hil_warnings)

# The glove routine (hil/bench/glove_bench.hpp) likewise, for the tests that compile the
# SenseGlove driver against the SGCore stand-in.
add_library(hil_glove_bench STATIC bench/glove_bench.cpp)
target_include_directories(hil_glove_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hil_glove_bench PUBLIC hil::drivers hil::util PRIVATE hil_warnings)

hil_library(hil_bench bench bench/bench.cpp)
target_link_libraries(hil_bench PUBLIC hil_arm_bench hil_glove_bench hil::drivers hil::sim)
# The real FCI and SenseGlove drivers, where their SDKs were found (drivers/fci/CMakeLists.txt,
# drivers/senseglove/CMakeLists.txt). Linked here and nowhere below hil/, so tests that compile
# the drivers against the SDK stand-ins link hil::sim only and never meet the real libraries.
if(HIL_HAVE_FRANKA)
  target_link_libraries(hil_bench PUBLIC hil::fci)
endif()
if(HIL_HAVE_SGCORE)
  target_link_libraries(hil_bench PUBLIC hil::senseglove)
endif()

# The model library the FCI server serves (devices/franka_model/CMakeLists.txt): built with the
# devices, its path in the build tree known to the server (its fallback when the library is not
# next to the running executable).
add_subdirectory(devices/franka_model)
hil_library(hil_devices devices devices/registry.cpp devices/emulation.cpp devices/standalone.cpp
  devices/fci_wire.cpp devices/fci_server.cpp devices/fci_emulated.cpp)
target_link_libraries(hil_devices PUBLIC hil::bench hil::sim hil::drivers Threads::Threads)
add_dependencies(hil_devices hil_franka_model)
target_compile_definitions(hil_devices PRIVATE
  HIL_MODEL_LIBRARY_NAME="$<TARGET_FILE_NAME:hil_franka_model>"
  HIL_MODEL_LIBRARY_BUILD_PATH="$<TARGET_FILE:hil_franka_model>")

hil_library(hil_calibration calibration
  calibration/calibration_file.cpp
  calibration/ft_calibration_routine.cpp
  calibration/calibrate_sim.cpp
  calibration/calibration_runner.cpp
)
target_link_libraries(hil_calibration PUBLIC hil::drivers hil::sim PRIVATE yaml-cpp)

hil_library(hil_scenario scenario
  scenario/scenario.cpp
  scenario/signals.cpp
  scenario/parser.cpp
  scenario/yaml_reader.cpp
  scenario/parser_stations.cpp
  scenario/parser_operator.cpp
  scenario/parser_events.cpp
  scenario/parser_criteria.cpp
)
# The parser reads a scenario's F/T calibration files (calibration: FILE) as the engine gets them.
target_link_libraries(hil_scenario PUBLIC hil::devices hil::calibration PRIVATE yaml-cpp)

hil_library(hil_record record record/mcap_writer.cpp record/recorder.cpp record/scene.cpp)
target_link_libraries(hil_record PUBLIC hil::scenario hil::util)

# The link over UDP: libsodium (Debian's libsodium-dev) for XChaCha20-Poly1305 and random bytes.
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET GLOBAL libsodium)
hil_library(hil_link link link/udp_wire.cpp link/udp_crypto.cpp link/udp_clock.cpp
  link/udp_key.cpp link/udp_endpoint.cpp)
target_link_libraries(hil_link PUBLIC hil::runtime PRIVATE PkgConfig::SODIUM)

hil_library(hil_engine engine
  engine/result.cpp
  engine/human.cpp
  engine/stations.cpp
  engine/criteria.cpp
  engine/bench_build.cpp
  engine/bench_devices.cpp
  engine/bench_signals.cpp
  engine/bench_scene.cpp
  engine/actions.cpp
  engine/engine.cpp
  engine/realtime.cpp
  engine/station_link.cpp
)
target_link_libraries(hil_engine
  PUBLIC hil::scenario hil::devices hil::record hil::runtime hil::calibration hil::link)

# ---- rendering and reports (hil/render, hil/report) ------------------------------------------
# OSMesa draws offscreen (no display, no GPU); libpng writes the frames; uPlot, the charting
# library, comes from the npm registry at the version hil/report/uplot/package-lock.json pins
# (npm ci checks its integrity hash) and is embedded into the binary, so report pages work
# offline and `hil` needs no node at run time.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET libpng)
find_program(HIL_NPM npm)
if(NOT HIL_NPM)
  message(FATAL_ERROR "npm is needed to fetch uPlot for the report pages (scripts/deps.sh "
                      "installs it; Debian: apt-get install nodejs npm)")
endif()
set(HIL_UPLOT_NPM ${CMAKE_CURRENT_BINARY_DIR}/uplot)
set(HIL_UPLOT_DIR ${HIL_UPLOT_NPM}/node_modules/uplot)
set(HIL_UPLOT_FILES ${HIL_UPLOT_DIR}/dist/uPlot.iife.min.js ${HIL_UPLOT_DIR}/dist/uPlot.min.css
    ${HIL_UPLOT_DIR}/LICENSE)
set(HIL_UPLOT_LOCK ${CMAKE_CURRENT_SOURCE_DIR}/report/uplot/package-lock.json)
add_custom_command(OUTPUT ${HIL_UPLOT_FILES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${HIL_UPLOT_NPM}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/report/uplot/package.json
          ${HIL_UPLOT_LOCK} ${HIL_UPLOT_NPM}
  COMMAND ${HIL_NPM} ci --prefix ${HIL_UPLOT_NPM} --no-audit --no-fund --prefer-offline
          --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${HIL_UPLOT_FILES}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/report/uplot/package.json ${HIL_UPLOT_LOCK}
  COMMENT "Fetching uPlot (npm ci, pinned by hil/report/uplot/package-lock.json)" VERBATIM)
set(HIL_UPLOT_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/hil/report/uplot_assets.cpp)
add_custom_command(OUTPUT ${HIL_UPLOT_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${HIL_UPLOT_CPP} -DNAMES=uplotJs|uplotCss|uplotLicense
          "-DFILES=${HIL_UPLOT_DIR}/dist/uPlot.iife.min.js|${HIL_UPLOT_DIR}/dist/uPlot.min.css|${HIL_UPLOT_DIR}/LICENSE"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/report/embed.cmake
  DEPENDS ${HIL_UPLOT_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/report/embed.cmake
  COMMENT "Embedding uPlot into the report writer" VERBATIM)
hil_library(hil_report report
  report/junit.cpp report/json_report.cpp report/summary.cpp report/sweep.cpp
  report/series.cpp report/report_observer.cpp report/report_page.cpp ${HIL_UPLOT_CPP}
  render/scene.cpp render/camera.cpp render/renderer.cpp render/png.cpp render/video.cpp)
target_link_libraries(hil_report PUBLIC hil::engine hil::util
  PRIVATE PkgConfig::OSMESA PkgConfig::LIBPNG)
set_source_files_properties(report/report_page.cpp PROPERTIES
  COMPILE_DEFINITIONS HIL_REPORT_VERSION="${PROJECT_VERSION}")
# ---- end rendering and reports ------------------------------------------------------------------

hil_library(hil_cli cli cli/run_command.cpp cli/station_command.cpp cli/two_stations.cpp
  cli/batch.cpp cli/commands.cpp cli/inspect.cpp cli/emulate_command.cpp cli/calibrate_command.cpp
  cli/reach_command.cpp)
target_link_libraries(hil_cli PUBLIC hil::report hil::engine hil::calibration hil::devices
  hil::link)

add_executable(hil cli/main.cpp)
target_include_directories(hil PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(hil PRIVATE hil::cli CLI11::CLI11 hil_warnings)
target_compile_definitions(hil PRIVATE HIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
