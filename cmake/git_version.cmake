# Run at BUILD time (custom target thixodem_version_header): writes the version header with the
# current git hash, touching it only when the text changes, so `--version` and the HDF5
# provenance attributes always name the commit that was built (and "-dirty" for local edits).
execute_process(COMMAND git rev-parse --short=12 HEAD
                WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE hash OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR hash STREQUAL "")
  set(hash "unknown")
else()
  execute_process(COMMAND git diff --quiet HEAD --
                  WORKING_DIRECTORY ${SOURCE_DIR} RESULT_VARIABLE dirty ERROR_QUIET)
  if(NOT dirty EQUAL 0)
    string(APPEND hash "-dirty")
  endif()
endif()
set(PROJECT_VERSION ${VERSION})
set(THIXODEM_GIT_HASH ${hash})
configure_file(${SOURCE_DIR}/cmake/version.hpp.in ${OUT} @ONLY)
