# Plants beyond the kinematic model (issue 4, docs/plants.md): the dynamic
# two-body plant with tyre forces, its tyre model, and the measurement
# imperfection channel. Sources go into the full library (hitchpilot), not the
# controller library a vehicle stack embeds; no new dependency.
target_sources(hitchpilot PRIVATE
  ${PROJECT_SOURCE_DIR}/src/plant/tire.cpp
  ${PROJECT_SOURCE_DIR}/src/plant/dynamic_plant.cpp
  ${PROJECT_SOURCE_DIR}/src/sim/measurement.cpp)

# The trailer-type table (scripts/trailer_types.sh -> docs/trailer-types.md).
add_executable(trailer_types ${PROJECT_SOURCE_DIR}/tools/trailer_types.cpp)
target_link_libraries(trailer_types PRIVATE hitchpilot hitchpilot_io)

# The MuJoCo plant (Debian: libmujoco-dev 2.2.2; header mujoco/mujoco.h,
# library mujoco). Wrapped like IPOPT in cmake/nmpc.cmake: an INTERFACE
# target in the library's export set, so a static hitchpilot's private link
# ($<LINK_ONLY:hitchpilot::hitchpilot_mujoco>) resolves in installed
# consumers without a find_package(mujoco) of their own. hitchpilot::control
# does not link it. Build tree: the found paths; install tree: the plain
# library name on the system path.
find_path(HITCHPILOT_MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
find_library(HITCHPILOT_MUJOCO_LIBRARY mujoco REQUIRED)
add_library(hitchpilot_mujoco INTERFACE)
set_target_properties(hitchpilot_mujoco PROPERTIES EXPORT_NAME hitchpilot_mujoco)
target_include_directories(hitchpilot_mujoco SYSTEM INTERFACE
  $<BUILD_INTERFACE:${HITCHPILOT_MUJOCO_INCLUDE_DIR}>)
target_link_libraries(hitchpilot_mujoco INTERFACE
  $<BUILD_INTERFACE:${HITCHPILOT_MUJOCO_LIBRARY}>
  $<INSTALL_INTERFACE:mujoco>)
install(TARGETS hitchpilot_mujoco EXPORT hitchpilotTargets)
target_sources(hitchpilot PRIVATE ${PROJECT_SOURCE_DIR}/src/plant/mujoco_plant.cpp)
target_link_libraries(hitchpilot PRIVATE hitchpilot_mujoco)
