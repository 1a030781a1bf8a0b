# The validation report (validation/report.py): its rules on synthetic summaries, and the quick
# configuration end to end. Both need Debian's python3 (matplotlib, numpy, h5py; the python3 on
# PATH may lack them): without it the pure-function test is not registered and the end-to-end
# script reports itself skipped (exit 77).
if(EXISTS /usr/bin/python3)
  execute_process(COMMAND /usr/bin/python3 -c "import tomllib, matplotlib, numpy"
                  RESULT_VARIABLE thixodem_report_python OUTPUT_QUIET ERROR_QUIET)
else()
  set(thixodem_report_python 1)
endif()
if(thixodem_report_python EQUAL 0)
  add_test(NAME "validation report: trends, Table 1 errors, scene edits and the cost model on synthetic inputs"
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_report_analysis.py)
  set_tests_properties("validation report: trends, Table 1 errors, scene edits and the cost model on synthetic inputs"
                       PROPERTIES ENVIRONMENT "THIXODEM_SOURCE_DIR=${PROJECT_SOURCE_DIR}" TIMEOUT 60)
else()
  message(STATUS "validation report tests: /usr/bin/python3 with tomllib, matplotlib and numpy not found; "
                 "the pure-function test is not registered, the end-to-end one will skip")
endif()
add_test(NAME "validation report: --quick writes REPORT.md with its sections and figures; --resume keeps and restarts runs"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report_quick.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:thixodem>)
set_tests_properties("validation report: --quick writes REPORT.md with its sections and figures; --resume keeps and restarts runs"
                     PROPERTIES SKIP_RETURN_CODE 77)
thixodem_test_timeout("validation report: --quick writes REPORT.md with its sections and figures; --resume keeps and restarts runs" 300)
