#include "kinetics/cvode_handle.hpp"

#include <nvector/nvector_serial.h>
#include <sundials/sundials_config.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace thixodem::kinetics::detail {

void check_cvode(int flag, const char* call, const char* detail) {
  if (flag >= 0) return;
  // CVodeGetReturnFlagName returns a malloc'ed copy.
  char* name = CVodeGetReturnFlagName(flag);
  std::string what = std::string("CVODE: ") + call + " failed: " + (name ? name : "?") + " (" +
                     std::to_string(flag) + ")";
  std::free(name);
  if (detail != nullptr && detail[0] != '\0') what += std::string(": ") + detail;
  throw std::runtime_error(what);
}

namespace {
#if SUNDIALS_VERSION_MAJOR < 7
void cvode_message(int error_code, const char* /*module*/, const char* function, char* msg,
                   void* handle) {
  static_cast<CvodeHandle*>(handle)->record_message(error_code, function, msg);
}
#endif
}  // namespace

void CvodeHandle::record_message(int error_code, const char* function, const char* message) {
  if (error_code == CV_WARNING) {
    ++warnings_;
    return;
  }
  // One line: CVODE's texts carry line breaks and runs of blanks.
  std::snprintf(last_error_, sizeof last_error_, "%s: %s", function ? function : "CVODE",
                message ? message : "");
  char* out = last_error_;
  bool blank = false;
  for (const char* in = last_error_; *in != '\0'; ++in) {
    const bool space = *in == ' ' || *in == '\n' || *in == '\t';
    if (space && blank) continue;
    *out++ = space ? ' ' : *in;
    blank = space;
  }
  *out = '\0';
}

void check_created(const void* p, const char* call) {
  if (p == nullptr) throw std::runtime_error(std::string("SUNDIALS: ") + call + " returned NULL");
}

CvodeHandle::CvodeHandle(int dim, CVRhsFn rhs, CVLsJacFn jac, void* user_data) : rhs_(rhs) {
#if SUNDIALS_VERSION_MAJOR >= 7
  if (SUNContext_Create(SUN_COMM_NULL, &ctx_) != 0) throw std::runtime_error("SUNContext_Create failed");
#else
  if (SUNContext_Create(nullptr, &ctx_) != 0) throw std::runtime_error("SUNContext_Create failed");
#endif
  try {
    y_ = N_VNew_Serial(static_cast<sunindextype>(dim), ctx_);
    check_created(y_, "N_VNew_Serial");
    N_VConst(0.0, y_);
    // Fused vector operations: fewer calls per step for the tiny states held here (dim = 4 for
    // the population ODE, 1 for Eq 11; CVODE clones y for its history and work vectors).
    check_cvode(N_VEnableFusedOps_Serial(y_, SUNTRUE), "N_VEnableFusedOps_Serial");
    A_ = SUNDenseMatrix(dim, dim, ctx_);
    check_created(A_, "SUNDenseMatrix");
    LS_ = SUNLinSol_Dense(y_, A_, ctx_);
    check_created(LS_, "SUNLinSol_Dense");
    mem_ = CVodeCreate(CV_BDF, ctx_);
    check_created(mem_, "CVodeCreate");
    check_cvode(CVodeInit(mem_, rhs_, 0.0, y_), "CVodeInit");
    initialised_ = true;
    check_cvode(CVodeSetUserData(mem_, user_data), "CVodeSetUserData");
#if SUNDIALS_VERSION_MAJOR < 7
    check_cvode(CVodeSetErrHandlerFn(mem_, cvode_message, this), "CVodeSetErrHandlerFn");
#endif
    check_cvode(CVodeSetLinearSolver(mem_, LS_, A_), "CVodeSetLinearSolver");
    check_cvode(CVodeSetJacFn(mem_, jac), "CVodeSetJacFn");
    configure(1e-8, 1e-14, 100000, 5);
  } catch (...) {
    release();
    throw;
  }
}

CvodeHandle::~CvodeHandle() { release(); }

void CvodeHandle::release() {
  if (mem_ != nullptr) CVodeFree(&mem_);
  if (LS_ != nullptr) SUNLinSolFree(LS_);
  if (A_ != nullptr) SUNMatDestroy(A_);
  if (y_ != nullptr) N_VDestroy(y_);
  if (ctx_ != nullptr) SUNContext_Free(&ctx_);
  mem_ = nullptr;
  LS_ = nullptr;
  A_ = nullptr;
  y_ = nullptr;
  ctx_ = nullptr;
}

void CvodeHandle::configure(double rtol, double atol, long max_steps, int max_order) {
  check_cvode(CVodeSStolerances(mem_, rtol, atol), "CVodeSStolerances");
  check_cvode(CVodeSetMaxNumSteps(mem_, max_steps), "CVodeSetMaxNumSteps");
  check_cvode(CVodeSetMaxOrd(mem_, max_order), "CVodeSetMaxOrd");
}

void CvodeHandle::restart(double t0, double t_stop) {
  last_error_[0] = '\0';
  warnings_ = 0;
  check_cvode(CVodeReInit(mem_, t0, y_), "CVodeReInit", last_error_);
  check_cvode(CVodeSetStopTime(mem_, t_stop), "CVodeSetStopTime", last_error_);
  t_stop_ = t_stop;
  stepped_ = false;
}

double CvodeHandle::advance(double tout) {
  // CVODE sizes its initial step from the first call's tout (cvHin: the distance to tout), so a
  // first call with an output time inside the segment would make the steps — and the state at
  // t_stop — depend on the outputs requested. The first step after a restart is therefore taken
  // alone, towards t_stop (CV_ONE_STEP); later calls (CV_NORMAL) step exactly as one call to
  // t_stop would and return the dense output at tout. Outputs only read the solution (tested:
  // a run's segment ends are bit-identical with and without outputs inside the segments).
  sunrealtype t = 0.0;
  if (!stepped_) {
    check_cvode(CVode(mem_, t_stop_, y_, &t, CV_ONE_STEP), "CVode", last_error_);
    stepped_ = true;
  }
  check_cvode(CVode(mem_, tout, y_, &t, CV_NORMAL), "CVode", last_error_);
  return t;
}

CvodeCounters CvodeHandle::counters() const {
  CvodeCounters c;
  check_cvode(CVodeGetNumSteps(mem_, &c.steps), "CVodeGetNumSteps");
  check_cvode(CVodeGetNumRhsEvals(mem_, &c.rhs_evals), "CVodeGetNumRhsEvals");
  check_cvode(CVodeGetNumErrTestFails(mem_, &c.err_test_fails), "CVodeGetNumErrTestFails");
  check_cvode(CVodeGetNumNonlinSolvIters(mem_, &c.nonlin_iters), "CVodeGetNumNonlinSolvIters");
  check_cvode(CVodeGetNumNonlinSolvConvFails(mem_, &c.nonlin_conv_fails),
              "CVodeGetNumNonlinSolvConvFails");
  check_cvode(CVodeGetNumLinSolvSetups(mem_, &c.lin_setups), "CVodeGetNumLinSolvSetups");
  check_cvode(CVodeGetNumJacEvals(mem_, &c.jac_evals), "CVodeGetNumJacEvals");
  c.warnings = warnings_;
  return c;
}

}  // namespace thixodem::kinetics::detail
