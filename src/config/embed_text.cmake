# cmake -DINPUT=<file> -DOUTPUT=<file.cc> -P embed_text.cmake
# Writes recoil::config::default_config_text() returning INPUT as a C++ raw string literal.
file(READ "${INPUT}" text)
set(delimiter "p64_toml")
string(FIND "${text}" ")${delimiter}\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${INPUT} contains the raw-string delimiter ')${delimiter}\"'")
endif()
file(WRITE "${OUTPUT}"
"// Generated from ${INPUT} by embed_text.cmake; do not edit.
#include \"config/loader.h\"

namespace recoil::config {

std::string_view default_config_text() {
  return R\"${delimiter}(${text})${delimiter}\";
}

}  // namespace recoil::config
")
