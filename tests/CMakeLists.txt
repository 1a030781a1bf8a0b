# One Catch2 executable per module; every TEST_CASE is a ctest test (catch_discover_tests runs
# each binary once at build time to list them). Catch2WithMain provides main().
add_subdirectory(io)
add_subdirectory(kinetics)
add_subdirectory(dem)
add_subdirectory(bonds)
add_subdirectory(cli)
add_subdirectory(coupling)
add_subdirectory(dem_physics)
add_subdirectory(dem_io)
add_subdirectory(coupled)
add_subdirectory(calibration)
add_subdirectory(reliability)
add_subdirectory(validation)

# Module boundaries: kinetics and dem never include each other; only coupling sees both; the
# DEM engine core (the contact pass, the world) includes no bond or clump header.
add_test(NAME "module boundaries: kinetics and dem are independent"
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/module_boundaries.cmake)

# The peers script's option handling (no LAMMPS needed: refused before anything runs).
add_test(NAME "bench peers: run_peers.sh refuses an unusable --one-worker-cpu and unknown options with exit status 2"
         COMMAND bash -c [=[
           out="$("$0" --thixodem "$1" --one-worker-cpu 99999 2>&1)"; rc=$?
           [[ $rc -eq 2 && "$out" == *"--one-worker-cpu"* ]] || { echo "rc $rc: $out"; exit 1; }
           out="$("$0" --thixodem "$1" --no-such-option 2>&1)"; rc=$?
           [[ $rc -eq 2 && "$out" == *"unknown option --no-such-option"* ]] || { echo "rc $rc: $out"; exit 1; }
           "$0" --help | grep -q -- "--one-worker-cpu CPU"]=]
                 ${PROJECT_SOURCE_DIR}/bench/peers/run_peers.sh $<TARGET_FILE:thixodem>)
# Its median of repeated runs: the middle value, or the mean of the middle two.
add_test(NAME "bench peers: run_peers.sh takes the median of an odd or even count of runs"
         COMMAND bash -c [=[
           for c in "1.5:1 2" "2.0:3 1 2" "2.5:4 1 3 2" "7.0:7" "nan:nan"; do
             got="$("$0" --median ${c#*:})"
             [[ "$got" == "${c%%:*}" ]] || { echo "median of ${c#*:}: $got, expected ${c%%:*}"; exit 1; }
           done]=]
                 ${PROJECT_SOURCE_DIR}/bench/peers/run_peers.sh)
