# Builds inside the hitchpilot tree, or on its own against an installed
# hitchpilot:  cmake -S examples/embed -B build-embed -DCMAKE_PREFIX_PATH=/install/prefix
# It links hitchpilot::control alone: the controller, its paths and models,
# and IPOPT, without the simulation's MuJoCo or the file formats' JSON.
cmake_minimum_required(VERSION 3.25)
if(NOT TARGET hitchpilot::control)
  project(hitchpilot_embed_example LANGUAGES CXX)
  find_package(hitchpilot REQUIRED COMPONENTS control)
endif()
add_executable(embed_controller embed_controller.cpp)
target_link_libraries(embed_controller PRIVATE hitchpilot::control)
target_compile_features(embed_controller PRIVATE cxx_std_20)
# Every ControlStatus handled: a status added to the library fails this build.
target_compile_options(embed_controller PRIVATE -Wall -Werror=switch)
