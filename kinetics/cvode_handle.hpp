#pragma once
// Internal (not part of the public API): an RAII owner of one CVODE BDF integrator with a dense
// matrix and dense direct linear solver — SUNContext, CVODE memory, N_Vector, SUNMatrix,
// SUNLinearSolver — created once and re-initialised (CVodeReInit) as often as needed. Every
// SUNDIALS return code is checked; a failure throws std::runtime_error naming the call and
// CVODE's flag name.
#include <cvode/cvode.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nvector.h>

namespace thixodem::kinetics::detail {

// Throws when flag < 0 (CVODE error codes are negative; warnings are > 0); `detail`, when not
// empty, is CVODE's own message and is appended.
void check_cvode(int flag, const char* call, const char* detail = nullptr);
// Throws when a SUNDIALS constructor returned nullptr.
void check_created(const void* p, const char* call);

struct CvodeCounters {
  long steps = 0, rhs_evals = 0, err_test_fails = 0, nonlin_iters = 0, nonlin_conv_fails = 0,
       lin_setups = 0, jac_evals = 0;
  long warnings = 0;  // CVODE warnings (e.g. "t + h = t") since the last restart
};

class CvodeHandle {
 public:
  CvodeHandle(int dim, CVRhsFn rhs, CVLsJacFn jac, void* user_data);
  ~CvodeHandle();
  CvodeHandle(const CvodeHandle&) = delete;
  CvodeHandle& operator=(const CvodeHandle&) = delete;

  double* y() { return N_VGetArrayPointer(y_); }
  // Tolerances, step limit and BDF order (call before or between re-initialisations).
  void configure(double rtol, double atol, long max_steps, int max_order);
  // Restart from the current contents of y() at time t0; integration may not pass t_stop.
  void restart(double t0, double t_stop);
  // Advance to tout (≤ t_stop); y() holds the solution there (CVODE's dense output). The steps
  // taken do not depend on the output times requested (each CVode call names t_stop).
  double advance(double tout);
  // CVODE's counters since the last restart.
  CvodeCounters counters() const;
  // CVODE's messages go here instead of stderr (SUNDIALS 6: CVodeSetErrHandlerFn): an error's
  // text is appended to the std::runtime_error thrown for it, warnings are counted.
  void record_message(int error_code, const char* function, const char* message);

 private:
  void release();
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver LS_ = nullptr;
  void* mem_ = nullptr;
  bool initialised_ = false;
  CVRhsFn rhs_;
  double t_stop_ = 0.0;   // of the current restart
  bool stepped_ = false;  // a step was taken since the last restart
  char last_error_[400] = {};  // CVODE's last error message (no allocation when it comes)
  long warnings_ = 0;
};

}  // namespace thixodem::kinetics::detail
