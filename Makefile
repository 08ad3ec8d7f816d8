# Front door (docs/interface.md): `make report` and `make test` on a fresh Debian 12 machine, as root.
# Both install the missing Debian packages, configure (preset `default`, tree build/) and build.
SHELL := /bin/bash
PACKAGES := build-essential cmake pkg-config \
  libosmesa6-dev libcairo2-dev libpango1.0-dev libpng-dev libeigen3-dev libboost-dev \
  libtomlplusplus-dev nlohmann-json3-dev libcli11-dev libtbb-dev \
  libkainjow-mustache-dev libgtest-dev libgmock-dev libbenchmark-dev \
  fonts-dejavu-core fonts-liberation2 poppler-utils python3-scipy ffmpeg clang-format clang-tidy ccache \
  libopenmpi-dev openmpi-bin \
  pybind11-dev python3-dev python3-numpy python3-pytest python3-jsonschema python3-matplotlib man-db
JOBS ?= $(shell nproc)
# Extra options of `make report`'s recoil call, e.g. REPORT_FLAGS=--fail-on-limit (exit 5 on a failed limit).
REPORT_FLAGS ?=

.PHONY: all deps configure build program test report bench bench-gap clean format format-check lint lint-changed long-functions

all: build

deps:
	@missing=$$(for p in $(PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:" $$missing; \
	  if [ "$$(id -u)" != 0 ]; then echo "error: missing packages and not root: $$missing" >&2; exit 1; fi; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	fi

configure: deps
	cmake --preset default >/dev/null

# `make report` builds only the program (and what it loads at run time: make such targets
# dependencies of `recoil` in CMake); `make test` builds everything, tests and benchmarks included.
build: configure
	cmake --build build -j$(JOBS)

program: configure
	cmake --build build -j$(JOBS) --target recoil

test: format-check build
	ctest --test-dir build --output-on-failure -j$(JOBS)

# Every configuration's report, then the two actions side by side: the Glock-17-class pistol's
# locked breech against the same pistol and cartridge as a straight blowback (reports/out/actions/).
report: program
	@shopt -s nullglob; cfgs=(reports/*.toml); \
	build/recoil report "$${cfgs[@]}" -o reports/out --junit reports/out/junit.xml $(REPORT_FLAGS)
	build/recoil compare reports/g17-class.toml reports/g17-class-blowback.toml -o reports/out/actions

bench: configure
	cmake --build build -j$(JOBS) --target recoil recoil_bench recoil_work_precision
	build/bench/recoil_bench --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
	python3 bench/compare_scipy.py --whole-process

# The gap bench over fresh draws of its design (DRAWS; the committed draw 0 runs in ctest), with
# the gates of tests/diagnose/gap_bench_gates.json, each rate printed with its 95 % interval: about
# 100 s per draw of 25 cases on 2 idle cores.
DRAWS ?= 1,2,3
bench-gap: program
	python3 bench/gap_bench/run_bench.py --check --draws $(DRAWS) --gates gap_bench --recoil build/recoil

# The C++ style: `make format` applies .clang-format; `make format-check` fails on any difference
# (make test runs it first).
CXX_SOURCES = $(shell git ls-files '*.cc' '*.h' 2>/dev/null)
format:
	clang-format -i $(CXX_SOURCES)

format-check: deps
	@command -v clang-format >/dev/null || { echo "format-check: clang-format not installed (apt-get install clang-format)"; exit 1; }
	clang-format --dry-run --Werror $(CXX_SOURCES)

# The agreed clang-tidy checks (.clang-tidy) over the project's own sources; every finding fails.
# It reads the per-source compile commands of the `dev` preset (build-dev/; the default preset's
# unity batches hide the sources).
lint: deps
	cmake --preset dev >/dev/null
	run-clang-tidy -quiet -p build-dev -j $(JOBS) '^$(CURDIR)/(src|render|tests|bench)/.*\.cc$$'

# `make lint` on the files a change touches: the .cc files of src/, render/, tests/ and bench/
# changed since BASE (default: the previous commit; CI sets it to the base of the commit range
# it tests), deleted files left out; a header is checked through the changed .cc files that
# include it (`make lint`, all of them, is the weekly run). It only configures build-dev/ (no
# second build: clang-tidy needs the per-source compile commands, not the objects; the sources
# generated at build time are not linted). Measured on 2 shared cores for the 3 files of a
# refactoring (xy_panel.cc, measurement.cc, compare.cc): 51 s from a fresh clone (13 s
# configure + 38 s clang-tidy), 26-45 s with build-dev/ configured before; the budget is 2 min.
BASE ?= HEAD~1
LINT_DIRS := src render tests bench
lint-changed: deps
	@git rev-parse --verify -q '$(BASE)^{commit}' >/dev/null || { echo "lint-changed: BASE=$(BASE) is not a commit" >&2; exit 1; }
	@files=$$(git diff --name-only --diff-filter=d '$(BASE)' -- $(addsuffix /*.cc,$(LINT_DIRS))); \
	if [ -z "$$files" ]; then echo "lint-changed: no .cc file of $(LINT_DIRS) changed since $(BASE)"; exit 0; fi; \
	echo "lint-changed: clang-tidy on" $$files; \
	cmake --preset dev >/dev/null && \
	run-clang-tidy -quiet -p build-dev -j $(JOBS) $$(for f in $$files; do echo "^$(CURDIR)/$$f$$"; done)

# The line budget: no function over 120 lines in src/ and render/ (tables marked [table] exempt).
long-functions:
	python3 .ci/long_functions.py src render

clean:
	rm -rf build build-dev build-debug
