# Tests of the recoil binary under faults (label "faults"): each a GoogleTest executable that runs
# RECOIL_BINARY. recoil_fault_test(name timeout [extra properties]). The budget clock of every run
# counts model evaluations and never advances (RECOIL_BUDGET_CLOCK, common/budget_clock.h): the
# default --budget of calibrate and diagnose is never spent, however slow the machine.
function(recoil_fault_test name timeout)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE GTest::gtest_main recoil_flags)
  target_compile_definitions(${name} PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/app ${PROJECT_SOURCE_DIR}/src)
  add_dependencies(${name} recoil)
  gtest_discover_tests(${name} PROPERTIES LABELS "faults" TIMEOUT ${timeout}
                       ENVIRONMENT "RECOIL_BUDGET_CLOCK=evaluations:0" ${ARGN})
endfunction()

# The command line under hostile input, huge requests and faults: each ends in its exit code
# within 10 s of CPU and 500 MB (run under ulimit -v -t), and stdout write errors exit 4.
recoil_fault_test(hostile_cli_test 120)

# Byte-identical outputs across runs and thread counts (SOURCE_DATE_EPOCH fixes the dates).
recoil_fault_test(determinism_test 300)

# Full disk and read-only output directory, on a tmpfs in a private mount namespace.
recoil_fault_test(output_faults_test 300)

# Chaos: runs stopped at fault points (kill -9, SIGINT, SIGTERM, SIGHUP), other PID namespaces.
recoil_fault_test(chaos_test 600)

# Memory bounded before work starts: each finding of issue 23 ends in exit 2 under ulimit -v,
# and the memory model of docs/limits.md holds against the binary's measured peak RSS.
recoil_fault_test(memory_test 300 RUN_SERIAL ON)
