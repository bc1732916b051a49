# talus: thin wrapper. Everything installs its own dependencies first (scripts/install-deps.sh).
BUILD      ?= build
ASAN_BUILD ?= build-asan
CUDA_BUILD ?= build-cuda
JOBS       ?= $(shell nproc)
CMAKE_GEN  := -G Ninja
NVCC       ?= $(shell command -v nvcc 2>/dev/null || echo /usr/local/cuda/bin/nvcc)

.PHONY: all deps build demo test test-all sanitize cuda bench clean

all: build

deps:
	@scripts/install-deps.sh

build: deps
	@cmake -S . -B $(BUILD) $(CMAKE_GEN) -DCMAKE_BUILD_TYPE=Release > /dev/null
	@cmake --build $(BUILD) -j $(JOBS)

# The embedded default scenario: a small Cidu-like dip-slope slide in stages (< 2 min on 2 cores).
demo: build
	$(BUILD)/apps/talus/talus run --out demo_out --overwrite

# Unit tests under AddressSanitizer + UndefinedBehaviorSanitizer.
sanitize: deps
	@cmake -S . -B $(ASAN_BUILD) $(CMAKE_GEN) -DCMAKE_BUILD_TYPE=Debug -DTALUS_SANITIZE=ON -DTALUS_BENCH=OFF > /dev/null
	@cmake --build $(ASAN_BUILD) -j $(JOBS) --target talus_unit_tests talus_app
	ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --test-dir $(ASAN_BUILD) -L unit --output-on-failure

# The CUDA configuration must compile even without a GPU (kernels for sm_90): the library, the
# program and the unit tests, where the CUDA checks are.
cuda: deps
	@if [ -x "$(NVCC)" ]; then \
	  cmake -S . -B $(CUDA_BUILD) $(CMAKE_GEN) -DCMAKE_BUILD_TYPE=Release -DTALUS_CUDA=ON -DCMAKE_CUDA_COMPILER=$(NVCC) -DTALUS_BENCH=OFF > /dev/null && \
	  cmake --build $(CUDA_BUILD) -j $(JOBS) --target talus_unit_tests talus_app && \
	  ctest --test-dir $(CUDA_BUILD) -L unit --output-on-failure; \
	else echo "cuda: nvcc not found; the CUDA build needs CUDA 13 (nvcc)"; exit 1; fi

# Fast suite: unit + validation (long cases excluded), the sanitizer build and the CUDA build.
test: build
	ctest --test-dir $(BUILD) -LE long --output-on-failure
	@$(MAKE) --no-print-directory sanitize
	@$(MAKE) --no-print-directory cuda

# Everything, long validation cases included.
test-all: build
	ctest --test-dir $(BUILD) --output-on-failure
	@$(MAKE) --no-print-directory sanitize
	@$(MAKE) --no-print-directory cuda

# Peer benchmark (installs LAMMPS and LIGGGHTS from Debian) and micro-benchmarks.
bench: build
	@scripts/install-deps.sh --bench
	bench/column_collapse/run_all.sh
	$(BUILD)/bench/talus_micro_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
	  | tee bench/results/micro_$$(date -u +%Y%m%dT%H%M%SZ).txt

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(CUDA_BUILD) demo_out
