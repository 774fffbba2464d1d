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
  scenario/parser.cpp
  scenario/commands.cpp
  bench/bench.cpp
  engine/result.cpp
  engine/human.cpp
  engine/stations.cpp
  engine/criteria.cpp
  engine/engine.cpp
  engine/run_command.cpp
  engine/report_util.cpp engine/junit.cpp engine/json_report.cpp engine/summary.cpp
  engine/batch.cpp
  record/mcap_writer.cpp record/recorder.cpp
)
add_library(hil::runtime ALIAS hil_runtime)
target_include_directories(hil_runtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hil_runtime PUBLIC hil::drivers hil::sim Threads::Threads
  PRIVATE yaml-cpp hil_warnings)

configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/hil/version.hpp @ONLY)

add_executable(hil main.cpp)
target_include_directories(hil PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(hil PRIVATE hil::runtime CLI11::CLI11 hil_warnings)
target_compile_definitions(hil PRIVATE HIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
