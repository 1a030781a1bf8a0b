# Fails if a kinetics source includes a dem header or vice versa (data flows one way:
# scenario -> kinetics / dem -> coupling -> outputs), if an engine or io includes the driver
# (the time loops sit above io's readers and writers), and if the DEM engine core knows the
# bonds or clumps: inside dem/ only the bond and clump files include the bond and clump
# headers (the contact pass knows the BondedLaw interface of dem/bonded_law.hpp, the step
# knows StepExtension), and no dem/ source looks an object's type up with dynamic_cast.
set(bad "")
foreach(pair "kinetics;dem" "dem;kinetics" "kinetics;coupling" "dem;coupling" "kinetics;io" "dem;io"
             "dem;driver" "kinetics;driver" "io;driver" "kinetics;bench" "dem;bench")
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

set(bond_clump_files bond_network parallel_bond clump_system clump_body)
file(GLOB dem_srcs ${SOURCE_DIR}/dem/*.hpp ${SOURCE_DIR}/dem/*.cpp)
list(LENGTH dem_srcs dem_count)
if(dem_count LESS 10)
  string(APPEND bad "found only ${dem_count} dem/ sources under ${SOURCE_DIR}: wrong SOURCE_DIR?\n")
endif()
foreach(f ${dem_srcs})
  get_filename_component(stem ${f} NAME_WE)
  list(FIND bond_clump_files ${stem} own)
  if(own EQUAL -1)
    file(STRINGS ${f} lines REGEX "#include[ \t]+\"dem/(bond_network|parallel_bond|clump_system|clump_body)\\.hpp\"")
    if(lines)
      string(APPEND bad "${f} (engine core) includes a bond or clump header: ${lines}\n")
    endif()
  endif()
  file(STRINGS ${f} lines REGEX "dynamic_cast")
  if(lines)
    string(APPEND bad "${f} uses dynamic_cast: ${lines}\n")
  endif()
endforeach()
if(bad)
  message(FATAL_ERROR "module boundary violated:\n${bad}")
endif()
message(STATUS "module boundaries hold")
