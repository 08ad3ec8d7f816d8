# recoil montecarlo: the sampler and statistics checked by statistics, and the command line
# (byte-identical files across -j, shards + merge and mpirun).
add_executable(montecarlo_test montecarlo_test.cc)
target_link_libraries(montecarlo_test PRIVATE recoil_analysis GTest::gtest_main)
gtest_discover_tests(montecarlo_test DISCOVERY_TIMEOUT 60)

add_executable(montecarlo_cli_test montecarlo_cli_test.cc)
target_link_libraries(montecarlo_cli_test PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json recoil_flags)
target_compile_definitions(montecarlo_cli_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>")
if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
  target_compile_definitions(montecarlo_cli_test PRIVATE RECOIL_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
add_dependencies(montecarlo_cli_test recoil)
gtest_discover_tests(montecarlo_cli_test PROPERTIES TIMEOUT 300)

# recoil sweep --shard i/N + merge, and under mpirun: the same mechanism as Monte Carlo.
add_executable(sweep_shard_cli_test sweep_shard_cli_test.cc)
target_link_libraries(sweep_shard_cli_test PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json recoil_flags)
target_compile_definitions(sweep_shard_cli_test PRIVATE RECOIL_BINARY="$<TARGET_FILE:recoil>")
if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
  target_compile_definitions(sweep_shard_cli_test PRIVATE RECOIL_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
add_dependencies(sweep_shard_cli_test recoil)
gtest_discover_tests(sweep_shard_cli_test PROPERTIES TIMEOUT 300)
