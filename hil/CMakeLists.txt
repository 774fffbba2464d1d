# The arm bench routine (hil/bench/arm_bench.hpp) on its own: it needs only the driver
# interfaces, so the tests that compile the FCI driver against the libfranka stand-in (which
# must not link hil::runtime) can run the very routine `hil bench fci://` runs.
add_library(hil_arm_bench STATIC bench/arm_bench.cpp)
target_include_directories(hil_arm_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hil_arm_bench PUBLIC hil::drivers PRIVATE hil_warnings)

# hil::runtime: loops and clocks, and (later) stations, link, scenario engine, recorder.
add_library(hil_runtime
  runtime/sim_clock.cpp
  runtime/pacer.cpp
  inspect.cpp
  calibration/calibration_file.cpp
  calibration/ft_calibration_routine.cpp
  calibration/calibrate_sim.cpp
  calibration/calibration_runner.cpp
  scenario/scenario.cpp
  scenario/signals.cpp
  scenario/parser.cpp scenario/yaml_reader.cpp scenario/parser_stations.cpp
  scenario/parser_operator.cpp scenario/parser_events.cpp scenario/parser_criteria.cpp
  scenario/commands.cpp
  bench/bench.cpp
  engine/result.cpp
  engine/human.cpp
  engine/stations.cpp
  engine/criteria.cpp
  engine/engine.cpp
  engine/emulation.cpp
  engine/run_command.cpp
  engine/report_util.cpp engine/junit.cpp engine/json_report.cpp engine/summary.cpp
  engine/batch.cpp
  record/mcap_writer.cpp record/recorder.cpp
)
add_library(hil::runtime ALIAS hil_runtime)
target_include_directories(hil_runtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hil_runtime PUBLIC hil::drivers hil::sim hil_arm_bench Threads::Threads
  PRIVATE yaml-cpp hil_warnings)
# The real FCI driver, where libfranka 0.9 was found (drivers/fci/CMakeLists.txt). Linked here
# and nowhere below hil/, so tests that compile the driver against the libfranka stand-in link
# hil::sim only and never meet the real library.
if(HIL_HAVE_FRANKA)
  target_link_libraries(hil_runtime PUBLIC hil::fci)
endif()
if(HIL_HAVE_SGCORE)
  target_link_libraries(hil_runtime PUBLIC hil::senseglove)
endif()

# ---- rendering and reports (hil/render, hil/report) ------------------------------------------
# OSMesa draws offscreen (no display, no GPU); libpng writes the frames; uPlot (vendored in
# third_party/uplot) is embedded into the binary so report pages work offline.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET libpng)
set(HIL_UPLOT_DIR ${PROJECT_SOURCE_DIR}/third_party/uplot)
set(HIL_UPLOT_FILES ${HIL_UPLOT_DIR}/uPlot.iife.min.js ${HIL_UPLOT_DIR}/uPlot.min.css
    ${HIL_UPLOT_DIR}/LICENSE)
set(HIL_UPLOT_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/hil/report/uplot_assets.cpp)
add_custom_command(OUTPUT ${HIL_UPLOT_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${HIL_UPLOT_CPP} -DNAMES=uplotJs|uplotCss|uplotLicense
          "-DFILES=${HIL_UPLOT_DIR}/uPlot.iife.min.js|${HIL_UPLOT_DIR}/uPlot.min.css|${HIL_UPLOT_DIR}/LICENSE"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/report/embed.cmake
  DEPENDS ${HIL_UPLOT_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/report/embed.cmake
  COMMENT "Embedding uPlot into the report writer" VERBATIM)
target_sources(hil_runtime PRIVATE
  render/scene.cpp render/camera.cpp render/renderer.cpp render/png.cpp render/video.cpp
  report/series.cpp report/report_observer.cpp report/report_page.cpp ${HIL_UPLOT_CPP})
target_link_libraries(hil_runtime PRIVATE PkgConfig::OSMESA PkgConfig::LIBPNG)
set_source_files_properties(report/report_page.cpp PROPERTIES
  COMPILE_DEFINITIONS HIL_REPORT_VERSION="${PROJECT_VERSION}")
# ---- end rendering and reports ------------------------------------------------------------------

configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/hil/version.hpp @ONLY)

add_executable(hil main.cpp)
target_include_directories(hil PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(hil PRIVATE hil::runtime CLI11::CLI11 hil_warnings)
target_compile_definitions(hil PRIVATE HIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
