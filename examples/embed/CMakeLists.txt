# Builds inside the hitchpilot tree, or on its own against an installed
# hitchpilot:  cmake -S examples/embed -B build-embed -DCMAKE_PREFIX_PATH=/install/prefix
cmake_minimum_required(VERSION 3.25)
if(NOT TARGET hitchpilot::hitchpilot)
  project(hitchpilot_embed_example LANGUAGES CXX)
  find_package(hitchpilot REQUIRED)
endif()
add_executable(embed_controller embed_controller.cpp)
target_link_libraries(embed_controller PRIVATE hitchpilot::hitchpilot)
target_compile_features(embed_controller PRIVATE cxx_std_20)
# Every ControlStatus handled: a status added to the library fails this build.
target_compile_options(embed_controller PRIVATE -Wall -Werror=switch)
