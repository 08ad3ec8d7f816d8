// The files of templates/, compiled into the binary at build time (cmake/embed_text.cmake),
// so a report looks the same wherever the program runs from.
#pragma once
#include <string_view>

namespace recoil::report {

std::string_view report_template();  ///< templates/report.html.mustache
std::string_view report_css();       ///< templates/report.css
std::string_view player_js();        ///< templates/player.js

}  // namespace recoil::report
