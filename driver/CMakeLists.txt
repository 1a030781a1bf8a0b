# driver: the time loops of the lab tests (the B-type viscometer, the flow table) and what they
# read from a run (steady torques, loop areas).
add_library(thixodem_driver
  viscometer_analysis.cpp
  viscometer_sample.cpp
  coupled_sample.cpp
  viscometer_run.cpp
  settle.cpp
  viscometer_report.cpp
)
target_include_directories(thixodem_driver PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(thixodem_driver PUBLIC thixodem_coupling thixodem_io PRIVATE thixodem_warnings)
