# Kinetics tests: the audit's public checks P1–P12 and the hard cases (stiff start, saturation,
# extreme shear, long schedules). Each case is fast.
add_executable(test_kinetics
  test_activation.cpp
  test_rest_state.cpp
  test_rest_segment.cpp
  test_shear_segment.cpp
  test_shear_closed_forms.cpp
  test_population_ode.cpp
  test_advance.cpp
  test_numerical_domain.cpp
  test_hard_cases.cpp
  test_gsl_crosscheck.cpp
  test_discrete_and_bonds.cpp
  test_verify_and_bench.cpp
)
target_link_libraries(test_kinetics PRIVATE thixodem_kinetics Catch2::Catch2WithMain thixodem_warnings)
catch_discover_tests(test_kinetics TEST_PREFIX "kinetics: ")

# advance() allocates nothing after its first call: a binary of its own, because it replaces the
# global allocation functions (and glibc's malloc family) with counting ones.
add_executable(test_kinetics_allocations test_advance_allocations.cpp)
target_link_libraries(test_kinetics_allocations PRIVATE thixodem_kinetics Catch2::Catch2WithMain
                                                        thixodem_warnings)
catch_discover_tests(test_kinetics_allocations TEST_PREFIX "kinetics: ")
