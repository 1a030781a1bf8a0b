add_executable(test_io test_atomic_file.cpp test_table_hdf5.cpp test_input_error.cpp)
target_link_libraries(test_io PRIVATE thixodem_io Catch2::Catch2WithMain thixodem_warnings)
catch_discover_tests(test_io TEST_PREFIX "io: ")
