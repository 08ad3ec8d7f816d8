# The blind gap-diagnosis bench (bench/gap_bench/README.md): `recoil diagnose` on every case of
# tests/data/gap_bench, each verdict checked against the expected answers in gap_bench_cases.tsv
# (run_bench.py --check: no false alarm, no confident attribution out of the library, the pair
# cases, the top-1 rates, median held-out shrink >= 70 % where attributed, and no data file naming
# its effect). Label gap_bench: `ctest -L gap_bench`.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# The gates are set below what the bench reaches over fresh draws, so that a redraw does not flip
# CI: over the committed draw and three fresh ones (run_bench.py --draws 1,2,3 and the committed draw, 2026-12-22, build 38034cb;
# README, "The gap bench") strong top-1 was 28 of 32 = 88 % (95 % Wilson interval 72-95 %), weak
# 24 of 32 = 75 % (58-87 %), pair 6 of 8 (41-93 %). Each gate is the lower end of its pooled
# interval rounded down to 5 %: strong 0.70, weak 0.55, pair 0.5 (case14, a gas after-effect seen
# on s alone, came out partial in two of the three fresh draws: the pair rule was "every case", which
# only the committed draw met). No false alarm and no confident attribution outside the library stay
# every-case rules (they held in all 4 draws: 12 of 12 no-effect, 16 of 16 outside cases).
# CI runs the committed draw only (time); `make bench-gap` runs draws 1-3 with the same gates.
# Its answer key names library effects, so it runs the diagnosis with the library effects alone
# (--kinds effect): with parameter candidates, a weak gas after-effect has true look-alikes among
# the fixed parameters (a P_max scale, t_m), which the extended bench below judges.
add_test(NAME the_gap_bench_verdicts_match_the_expected_answers
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/gap_bench/run_bench.py --check
                 --min-top1-strong 0.70 --min-top1-weak 0.55 --min-pair 0.5 --min-shrink 0.7
                 --diagnose-arg=--kinds=effect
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
                 --min-top1-strong 0 --min-top1-weak 0 --min-shrink 0
                 --every-case-of parameter,sensor,compound
                 --data ${PROJECT_SOURCE_DIR}/tests/data/gap_bench_extended
                 --cases ${CMAKE_CURRENT_SOURCE_DIR}/gap_bench_extended_cases.tsv
                 --recoil $<TARGET_FILE:recoil>)
set_tests_properties(the_extended_gap_bench_verdicts_match_the_expected_answers PROPERTIES
                     LABELS gap_bench TIMEOUT 1800 PROCESSORS 2 ENVIRONMENT "RECOIL_BUDGET_CLOCK=evaluations:0")
