# The NMPC baseline controller (issue 3, docs/nmpc.md) and the articulation
# plan of the paper's controller (docs/controller.md): their sources go into
# the controller library (hitchpilot_control), which links IPOPT privately.
#
# IPOPT comes from pkg-config (Debian: coinor-libipopt-dev). It is wrapped in
# an INTERFACE target, hitchpilot_ipopt, that is installed into the same
# export set as the libraries: a static hitchpilot_control exports its private link as
# $<LINK_ONLY:hitchpilot::hitchpilot_ipopt>, and that target is then defined
# by hitchpilotTargets.cmake itself, so find_package(hitchpilot) needs no
# pkg-config call of its own. Installed consumers link IPOPT by the plain
# library names pkg-config gives (found on the system's library path).

find_package(PkgConfig REQUIRED)
pkg_check_modules(HITCHPILOT_IPOPT REQUIRED ipopt>=3.11)

add_library(hitchpilot_ipopt INTERFACE)
set_target_properties(hitchpilot_ipopt PROPERTIES EXPORT_NAME hitchpilot_ipopt)
# Build tree: the full paths pkg-config resolved. Install tree: plain names
# and the search directories from ipopt.pc. IPOPT's headers are used only by
# the library's sources, never by the installed headers.
target_include_directories(hitchpilot_ipopt SYSTEM INTERFACE
  $<BUILD_INTERFACE:${HITCHPILOT_IPOPT_INCLUDE_DIRS}>)
target_compile_options(hitchpilot_ipopt INTERFACE
  $<BUILD_INTERFACE:${HITCHPILOT_IPOPT_CFLAGS_OTHER}>)
target_link_libraries(hitchpilot_ipopt INTERFACE
  $<BUILD_INTERFACE:${HITCHPILOT_IPOPT_LINK_LIBRARIES}>
  $<INSTALL_INTERFACE:${HITCHPILOT_IPOPT_LIBRARIES}>)
target_link_directories(hitchpilot_ipopt INTERFACE
  $<INSTALL_INTERFACE:${HITCHPILOT_IPOPT_LIBRARY_DIRS}>)
install(TARGETS hitchpilot_ipopt EXPORT hitchpilotTargets)

target_sources(hitchpilot_control PRIVATE
  ${PROJECT_SOURCE_DIR}/src/control/nmpc_controller.cpp
  ${PROJECT_SOURCE_DIR}/src/control/nmpc_transcription.cpp
  ${PROJECT_SOURCE_DIR}/src/lateral/articulation_plan.cpp
  ${PROJECT_SOURCE_DIR}/src/core/ipopt_lock.cpp)
target_link_libraries(hitchpilot_control PRIVATE hitchpilot_ipopt)
