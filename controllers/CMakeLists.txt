# hil::controllers: the paper's controllers and their maths. Links Eigen, KDL and urdfdom and
# nothing else (DESIGN.md): no Bullet, no sockets, no threads, no clock.
add_library(hil_controllers
  arm_model.cpp
  urdf_to_kdl.cpp
  device_types.cpp
  ft_calibration.cpp
  hand_mapping.cpp
  avatar_arm_controller.cpp
  limit_avoidance.cpp
  operator_arm_controller.cpp
  vr_controller.cpp
)
add_library(hil::controllers ALIAS hil_controllers)
target_include_directories(hil_controllers PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(hil_controllers SYSTEM PUBLIC ${orocos_kdl_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS})
target_link_libraries(hil_controllers
  PUBLIC Eigen3::Eigen ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES}
  PRIVATE hil_warnings)
