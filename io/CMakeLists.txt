# io: what enters (scenario files, input errors) and what leaves (CSV, HDF5, XDMF) — written
# atomically. Depends on the engines' public headers only, never on their internals.
add_library(thixodem_io
  input_error.cpp
  atomic_file.cpp
  table.cpp
  hdf5_writer.cpp
  sealed_file.cpp          # the SHA-256 seal in every HDF5 file's user block, checked before reading back
  toml_reader.cpp          # typed TOML access with file:line:key errors
  scenario_kinetics.cpp    # kinetics scenario format (docs/SCENARIO.md)
  kinetics_output.cpp      # DIR/kinetics.csv + DIR/kinetics.h5
  scene_dem.cpp            # DEM scene format (docs/DEM_IO.md) -> dem::World
  dem_output.cpp           # DIR/dem.h5 (index) + dem_parts/ + dem.xdmf + dem_timeseries.csv, appended by parts
  bonds_clumps_h5.cpp      # bonds, break log and clumps in snapshots; their checkpoint
  scene_coupled.cpp        # the scene of a coupled run (docs/SCENARIO.md)
  scene_coupled_domain.cpp # its numerical domain: limits checked before the run starts
  dem_checkpoint.cpp       # DIR/checkpoint.h5: the state to continue + where the outputs stood
  calibration_scene.cpp    # the calibration file of thixodem calibrate; edits of a scene's text
)
target_include_directories(thixodem_io PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(thixodem_io
  PUBLIC HDF5::HDF5 tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
  PRIVATE thixodem_warnings OpenSSL::Crypto)
# the kinetics scenario reader fills kinetics/ structs and uses its paper series.
target_link_libraries(thixodem_io PUBLIC thixodem_kinetics)
add_dependencies(thixodem_io thixodem_version_header)
# the DEM scene reader builds dem::World; the DEM output writer reads it.
target_link_libraries(thixodem_io PUBLIC thixodem_dem)
