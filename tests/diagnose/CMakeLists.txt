# The blind gap-diagnosis bench (bench/gap_bench/README.md): `recoil diagnose` on every case of
# tests/data/gap_bench, each verdict checked against the expected answers in gap_bench_cases.tsv
# (run_bench.py --check: no false alarm, no confident attribution out of the library, the pair
# cases, the top-1 rates, median held-out shrink >= 70 % where attributed, and no data file naming
# its effect). Label gap_bench: `ctest -L gap_bench`.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# The gates (and the diagnose arguments) are the bench's entry in gap_bench_gates.json, their one
# home, with the reasons for each number; `make bench-gap` reads the same entry over fresh draws.
# CI runs the committed draw only (time).
add_test(NAME the_gap_bench_verdicts_match_the_expected_answers
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/gap_bench/run_bench.py --check
                 --gates gap_bench
                 --recoil $<TARGET_FILE:recoil>)
# It uses both cores itself (the diagnosis is parallel): nothing else runs beside it. The budget
# clock counts model evaluations and never advances (common/budget_clock.h), so no verdict is
# made provisional by a slow machine.
set_tests_properties(the_gap_bench_verdicts_match_the_expected_answers PROPERTIES
                     LABELS gap_bench TIMEOUT 1800 PROCESSORS 2 ENVIRONMENT "RECOIL_BUDGET_CLOCK=evaluations:0")

# The bench's own parsing and figures on fake diagnosis.json files (no recoil run): fast.
add_test(NAME the_gap_bench_reads_verdicts_and_computes_its_figures
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_bench_test.py)
set_tests_properties(the_gap_bench_reads_verdicts_and_computes_its_figures PROPERTIES TIMEOUT 60)

# The extended families (wrong fixed parameters, sensor faults, two causes at once, more
# no-effect cases), tests/data/gap_bench_extended, with every family's diagnosis (parameter,
# sensor and effect candidates). Checked: every case of every family gets an accepted verdict
# (wrong parameters named as parameters, sensor faults as sensors on their channel, a compound
# gap's first cause named, no false alarm); its per-family figures are printed. About a minute
# on 2 cores since fits run side by side and read the dense output (it was 2 minutes, and
# left out of CI); `ctest -L gap_bench` runs both benches.
add_test(NAME the_extended_gap_bench_verdicts_match_the_expected_answers
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/gap_bench/run_bench.py --check
                 --gates gap_bench_extended
                 --data ${PROJECT_SOURCE_DIR}/tests/data/gap_bench_extended
                 --cases ${CMAKE_CURRENT_SOURCE_DIR}/gap_bench_extended_cases.tsv
                 --recoil $<TARGET_FILE:recoil>)
set_tests_properties(the_extended_gap_bench_verdicts_match_the_expected_answers PROPERTIES
                     LABELS gap_bench TIMEOUT 1800 PROCESSORS 2 ENVIRONMENT "RECOIL_BUDGET_CLOCK=evaluations:0")

# The rig families (records as rigs make them: accelerometers on receiver and slide, markers only,
# grip force sensors, declared low-passes, delays and rates, undeclared sensor faults),
# tests/data/gap_bench_rig, with every kind of candidate; its gates in gap_bench_gates.json.
add_test(NAME the_rig_gap_bench_verdicts_match_the_expected_answers
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/gap_bench/run_bench.py --check
                 --gates gap_bench_rig
                 --data ${PROJECT_SOURCE_DIR}/tests/data/gap_bench_rig
                 --cases ${CMAKE_CURRENT_SOURCE_DIR}/gap_bench_rig_cases.tsv
                 --recoil $<TARGET_FILE:recoil>)
set_tests_properties(the_rig_gap_bench_verdicts_match_the_expected_answers PROPERTIES
                     LABELS gap_bench TIMEOUT 1800 PROCESSORS 2 ENVIRONMENT "RECOIL_BUDGET_CLOCK=evaluations:0")
