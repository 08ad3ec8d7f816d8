# recoil montecarlo: the sampler and statistics checked by statistics, and the command line
# (byte-identical files across -j, shards + merge and mpirun).
add_executable(montecarlo_test montecarlo_test.cc)
target_link_libraries(montecarlo_test PRIVATE recoil_analysis GTest::gtest_main)
gtest_discover_tests(montecarlo_test DISCOVERY_TIMEOUT 60)

# The command lines: montecarlo (-j, shards + merge, mpirun) and sweep --shard i/N + merge and
# under mpirun (the same mechanism).
foreach(t montecarlo_cli_test sweep_shard_cli_test)
  add_executable(${t} ${t}.cc)
  target_link_libraries(${t} PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json recoil_flags)
  target_compile_definitions(${t} PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>" RECOIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
    target_compile_definitions(${t} PRIVATE RECOIL_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  endif()
  add_dependencies(${t} recoil)
  gtest_discover_tests(${t} PROPERTIES TIMEOUT 300)
endforeach()

# The sanitizer stages of .ci/run: the sampler and statistics under ASan+UBSan; samples on two
# threads under ThreadSanitizer.
recoil_sanitizer_test(montecarlo montecarlo_test LABEL sanitize FILTER "*")
recoil_sanitizer_test(montecarlo montecarlo_test LABEL tsan FILTER "MonteCarloRun.*")
