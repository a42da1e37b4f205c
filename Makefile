# hx — make targets. `make test` is what CI runs; `make demo` runs the pipeline on the simulated hand.
CARGO ?= cargo
HX = target/release/hx

.PHONY: build release test fmt fmt-check clippy bench demo experiment clean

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

# fmt check, clippy with warnings denied, all tests.
test: fmt-check clippy
	$(CARGO) test --all-targets
	$(CARGO) test --doc

bench:
	$(CARGO) bench

demo: release
	@sh demos/demo.sh $(HX)

# The Table I experiment (2 tasks x 3 objects x 2 methods x 10 repetitions), then hx evaluate.
experiment: release
	@sh demos/experiment.sh $(HX) results/experiment

clean:
	$(CARGO) clean
