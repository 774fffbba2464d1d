# hil_franka_model: the model library FCI's LoadModelLibrary serves (franka_model.cpp), a shared
# object a libfranka 0.9 program dlopen()s. It is built from the controllers' sources of
# ArmModel compiled into it (position-independent, hidden), not from the hil::controllers
# archive, so it holds nothing of the bench but its own copy of the model; it exports exactly
# the symbols of exports.map. Its dependencies at run time are Debian's KDL and urdfdom.
# Built next to the hil binary, where the FCI server looks for it first
# (hil/devices/fci_server.cpp).
set(HIL_PANDA_URDF ${PROJECT_SOURCE_DIR}/fixtures/urdf/panda.urdf)
set(HIL_PANDA_URDF_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/panda_urdf.cpp)
add_custom_command(OUTPUT ${HIL_PANDA_URDF_CPP}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/generated
  COMMAND ${CMAKE_COMMAND} -DIN=${HIL_PANDA_URDF} -DOUT=${HIL_PANDA_URDF_CPP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_urdf.cmake
  DEPENDS ${HIL_PANDA_URDF} ${CMAKE_CURRENT_SOURCE_DIR}/embed_urdf.cmake
  COMMENT "Embedding the Panda URDF into the model library" VERBATIM)

add_library(hil_franka_model MODULE
  franka_model.cpp
  ${HIL_PANDA_URDF_CPP}
  ${PROJECT_SOURCE_DIR}/controllers/arm_model.cpp
  ${PROJECT_SOURCE_DIR}/controllers/urdf_to_kdl.cpp)
target_include_directories(hil_franka_model PRIVATE ${PROJECT_SOURCE_DIR})
target_include_directories(hil_franka_model SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS}
  ${urdfdom_INCLUDE_DIRS})
target_link_libraries(hil_franka_model PRIVATE Eigen3::Eigen ${orocos_kdl_LIBRARIES}
  ${urdfdom_LIBRARIES} hil_warnings)
set(HIL_FRANKA_MODEL_EXPORTS ${CMAKE_CURRENT_SOURCE_DIR}/exports.map)
set_target_properties(hil_franka_model PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/hil
  LINK_DEPENDS ${HIL_FRANKA_MODEL_EXPORTS})
# The served file carries no debug sections (they are most of its size); every library it needs
# must be named at link time (not under the sanitizers, whose runtime the executable brings).
target_link_options(hil_franka_model PRIVATE
  LINKER:--version-script=${HIL_FRANKA_MODEL_EXPORTS} LINKER:--strip-debug
  $<$<NOT:$<OR:$<BOOL:${HIL_SANITIZE}>,$<BOOL:${HIL_TSAN}>>>:LINKER:-z,defs>)
