# thixodem_kinetics: the population kinetics of the paper (Eqs 1–17) — closed forms, the
# population ODE (CVODE BDF, analytic Jacobian), GSL cross-checks, verification and
# work–precision. No DEM code (dependency rule: tests/module_boundaries.cmake).
add_library(thixodem_kinetics
  activation.cpp
  rates.cpp
  rest_state.cpp
  rest_segment.cpp
  shear_segment.cpp
  shear_closed_forms.cpp
  population_rhs.cpp
  cvode_handle.cpp
  population_ode.cpp
  eq11_ode.cpp
  gsl_crosscheck.cpp
  discrete_classes.cpp
  bond_stiffness.cpp
  paper_series.cpp
  state_point.cpp
  verify_eq12.cpp
  work_precision.cpp
)
target_include_directories(thixodem_kinetics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(thixodem_kinetics
  PRIVATE SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense
          GSL::gsl thixodem_warnings)
