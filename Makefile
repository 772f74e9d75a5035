# froth: `make demo` runs the example scene end to end, `make test` runs the
# tests; both install what is missing first (`make deps`).

CARGO ?= cargo
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
# Debian packages the tests use: the plot font of `froth validate`, and
# meshio (read by /usr/bin/python3) to check the cache with a real reader,
# and POV-Ray, which renders the bubble includes in the tests, OpenVDB's
# tools, and ffmpeg, which makes froth preview's MP4.
DEB_PACKAGES := fonts-dejavu-core python3-meshio povray libopenvdb-tools python3-openvdb ffmpeg

.PHONY: all build demo test test-all deps bench bench-scenes bench-preview validate validate-docs clean

all: build

deps:
	@command -v $(CARGO) >/dev/null || { echo "make deps: cargo (Rust) is required: https://rustup.rs"; exit 1; }
	@missing=""; for p in $(DEB_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
		echo "make deps: installing$$missing"; \
		$(SUDO) apt-get update -qq && $(SUDO) DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	fi

build:
	$(CARGO) build --profile dist

demo: deps build
	$(MAKE) -C pipeline dambreak RENDER_FRAMES=25-25
	$(MAKE) -C pipeline beer_ale VARIANT=demo RENDER_FRAMES=13-15
	@echo "demo: pictures in out/beer_ale/composite/ and out/dambreak/composite/ (composited frames and contact sheets of every layer), layers in out/<scene>/render/"

# FROTH_REQUIRE_TOOLS=1: a test whose outside program (POV-Ray, OpenVDB's
# tools, meshio) is missing fails, naming it, instead of skipping.
test: deps
	FROTH_REQUIRE_TOOLS=1 $(CARGO) test --release

# Also the ignored tests, the known failures, which fail
# (docs/validation.md#known-failures); among them the 2.5 mm dam break, about
# 11 minutes alone on 2 cores.
test-all: deps
	FROTH_REQUIRE_TOOLS=1 $(CARGO) test --release -- --include-ignored

# The benchmarks, then their ratios into docs/performance.md (benches/ratios.py;
# docs/performance.md#benchmarks). Five to ten minutes on 2 cores; the surface
# benchmark against splashsurf runs only where splashsurf and hyperfine are
# installed (benches/surface/run.sh says how).
bench: deps
	rm -rf target/criterion target/bench
	$(CARGO) bench --bench step
	$(CARGO) bench --bench vdb
	if command -v $${SPLASHSURF:-splashsurf} >/dev/null && command -v hyperfine >/dev/null; then \
		sh benches/surface/run.sh out/bench_sphere; \
	else echo "bench: splashsurf or hyperfine not found, surface benchmark not run"; fi
	python3 benches/ratios.py docs/performance.md --surface out/bench_sphere

# Every shipped scene's preview simulated, its time and memory into
# docs/performance.md#scenes (benches/scenes.py).
bench-scenes: deps build
	python3 benches/scenes.py docs/performance.md --froth target/dist/froth --out out/bench_scenes

# froth preview against POV-Ray's render of the same frame at the same size,
# every shipped scene's preview at frame 3, into docs/performance.md#preview
# (benches/preview.py; a few minutes on 2 cores, most of it POV-Ray).
bench-preview: deps build
	python3 benches/preview.py docs/performance.md --froth target/dist/froth --out out/bench_preview

validate: deps build
	target/dist/froth validate --report out/validate

# The quick validation run, its tables written into docs/validation.md between
# the cases' markers (docs/validation.md; about three minutes on 2 cores after
# the build).
validate-docs: deps build
	target/dist/froth validate --quick --report out/validate-quick --doc docs/validation.md

clean:
	$(CARGO) clean
	rm -rf out
