# cmake -DINPUT=<file> -DOUTPUT=<file.cc> -DHEADER=<include> -DNAMESPACE=<ns> -DFUNCTION=<name>
#       [-DDELIMITER=<raw-string delimiter>] -P embed_text.cmake
# Writes `std::string_view <NAMESPACE>::<FUNCTION>()` returning INPUT as a C++ raw string
# literal, so a file of the source tree is compiled into the binary and can never drift.
file(READ "${INPUT}" text)
if(NOT DEFINED DELIMITER)
  set(DELIMITER "embedded")
endif()
string(FIND "${text}" ")${DELIMITER}\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${INPUT} contains the raw-string delimiter ')${DELIMITER}\"'")
endif()
file(WRITE "${OUTPUT}"
"// Generated from ${INPUT} by cmake/embed_text.cmake; do not edit.
#include \"${HEADER}\"

namespace ${NAMESPACE} {

std::string_view ${FUNCTION}() {
  return R\"${DELIMITER}(${text})${DELIMITER}\";
}

}  // namespace ${NAMESPACE}
")
