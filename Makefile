# hx — make targets. `make test` is what CI runs; `make demo` runs the pipeline on the simulated hand.
CARGO ?= cargo
HX = target/release/hx

.PHONY: build release test test-fast test-ros2 venv-ros2 fmt fmt-check clippy bench demo demos experiment benchmark clean

build:
	$(CARGO) build

release:
	$(CARGO) build --release

fmt:
	$(CARGO) fmt

fmt-check:
	$(CARGO) fmt --check

clippy:
	$(CARGO) clippy --all-targets -- -D warnings

# fmt check, clippy with warnings denied, all tests (unit, integration, doc); the benches are compiled, not run
# (`make bench` runs them); the API docs build without warnings (no broken intra-doc links).
test: fmt-check clippy
	$(CARGO) test --lib --bins --tests
	$(MAKE) test-ros2
	$(CARGO) test --benches --no-run
	$(CARGO) test --doc
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --no-deps

# The official ROS 2 readers (rosbags, mcap-ros2-support) on a log of every command (tests/it/ros2.rs, ignored
# by a plain `cargo test` because it needs Python): a venv with pinned versions, created on first use.
ROS2_VENV ?= target/venv-ros2
ROS2_PIP = rosbags==0.11.9 mcap==1.6.0 mcap-ros2-support==0.6.0
venv-ros2: $(ROS2_VENV)/.installed
$(ROS2_VENV)/.installed:
	python3 -m venv $(ROS2_VENV)
	$(ROS2_VENV)/bin/pip install --quiet $(ROS2_PIP)
	touch $@
test-ros2: venv-ros2
	HX_ROS2_PYTHON=$(abspath $(ROS2_VENV))/bin/python $(CARGO) test --test it -- --include-ignored ros2::

# The quick path while developing: unit tests and the integration tests that simulate no physics.
# The integration tests are one binary (tests/it/main.rs, one module per area), selected here by module.
FAST_TESTS = frame:: grasp:: hand:: log:: dmp:: eval:: explore:: params::
test-fast:
	$(CARGO) test --lib
	$(CARGO) test --test it -- $(FAST_TESTS)

bench:
	$(CARGO) bench

# Regenerates the shipped demonstrations demos/task1.mcap and demos/task2.mcap (hx record, obj1, seed 0).
demos: release
	$(HX) record --task task1 --object obj1 --seed 0 -o demos/task1.mcap
	$(HX) record --task task2 --object obj1 --seed 0 -o demos/task2.mcap

demo: release
	@sh demos/demo.sh $(HX)

# The Table I experiment (2 tasks x 3 objects x 2 methods x 10 repetitions), then hx evaluate.
experiment: release
	@sh demos/experiment.sh $(HX) results/experiment

# The object-suite benchmark (docs/benchmark.md): 63 generated objects (9 of each family) x seeds 0-2, each
# explored, then task 2 with the method and the baseline, on all cores; outputs in results/benchmark/.
BENCH_SUITE ?= --family all --count 63 --seed 4242
BENCH_SEEDS ?= 0-2
BENCH_OUT ?= results/benchmark
benchmark: release
	$(HX) benchmark $(BENCH_SUITE) --seeds $(BENCH_SEEDS) -o $(BENCH_OUT)

clean:
	$(CARGO) clean

# The mutation fuzz of every reader (tests/it/fuzz.rs) for 10 minutes on the release binary; `make test` runs
# the same harness for about a minute.
.PHONY: fuzz
fuzz:
	HX_FUZZ_SECONDS=600 $(CARGO) test --release --test it -- --nocapture fuzz::
