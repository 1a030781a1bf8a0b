# Fails if a kinetics source includes a dem header or vice versa (data flows one way:
# scenario -> kinetics / dem -> coupling -> outputs), or if an engine or io includes the
# driver (the time loops sit above io's readers and writers).
set(bad "")
foreach(pair "kinetics;dem" "dem;kinetics" "kinetics;coupling" "dem;coupling" "kinetics;io" "dem;io"
             "dem;driver" "kinetics;driver" "io;driver")
  list(GET pair 0 module)
  list(GET pair 1 forbidden)
  file(GLOB_RECURSE srcs ${SOURCE_DIR}/${module}/*.hpp ${SOURCE_DIR}/${module}/*.cpp)
  foreach(f ${srcs})
    file(STRINGS ${f} lines REGEX "#include[ \t]+\"${forbidden}/")
    if(lines)
      string(APPEND bad "${f} includes ${forbidden}/: ${lines}\n")
    endif()
  endforeach()
endforeach()
if(bad)
  message(FATAL_ERROR "module boundary violated:\n${bad}")
endif()
message(STATUS "module boundaries hold")
