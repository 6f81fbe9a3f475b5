#pragma once
// The report's front end (web/, bundled at build time by cmake/report.cmake),
// embedded in the binary so a report needs no file beside it.

#include <string_view>

namespace hitchpilot::io::report_assets {

std::string_view script();      ///< The bundled JavaScript (an IIFE).
std::string_view stylesheet();  ///< The bundled CSS.

}  // namespace hitchpilot::io::report_assets
