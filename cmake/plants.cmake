# Plants beyond the kinematic model (issue 4, docs/plants.md): the dynamic
# two-body plant with tyre forces, its tyre model, and the measurement
# imperfection channel. Sources go into the core library; no new dependency.
target_sources(hitchpilot PRIVATE
  ${PROJECT_SOURCE_DIR}/src/plant/tire.cpp
  ${PROJECT_SOURCE_DIR}/src/plant/dynamic_plant.cpp
  ${PROJECT_SOURCE_DIR}/src/sim/measurement.cpp)
