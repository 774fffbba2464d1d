# hil::sim: the Bullet world (double precision) and the simulated devices that live in it
# (SimArm with FCI semantics, SimFtSensor, SimHand, SimGlove). Only this target sees Bullet;
# controllers/ never does.
#
# Debian's find_package(Bullet) finds the single-precision libraries. bullet-float64's pkg-config
# file carries -DBT_USE_DOUBLE_PRECISION, and linking it PUBLIC hands that define to every target
# that includes a Bullet header through us (tests, the bench), so btScalar is 8 bytes everywhere.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)

add_library(hil_sim
  bullet/compound_pair_algorithm.cpp
  bullet/dispatch.cpp
  bullet/joint_constraints.cpp
  bullet/sensing_solver.cpp
  world.cpp
  world_build.cpp
  world_file.cpp
  world_urdf.cpp
  world_visit.cpp
  sim_arm.cpp
  kinematic_arm.cpp
  sim_ft_sensor.cpp
  sim_hand.cpp
  sim_glove.cpp
)
add_library(hil::sim ALIAS hil_sim)
target_include_directories(hil_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hil_sim
  PUBLIC hil::drivers PkgConfig::BULLET
  PRIVATE yaml-cpp hil_warnings)
