# The one front door. `make demo` runs the main job, `make test` every test.
# Both create .venv and build what they need; neither needs root (the Debian
# packages are checked by tools/ensure-system-deps.sh, which .ci/run runs as root).

PY      := .venv/bin/python
STAMP   := .venv/.installed
JOBS    ?= 2
FUZZ_SECONDS ?= 20

.PHONY: pio-test all demo test generate check-generated build test-cpp test-asan cross idf-check fuzz test-py bench reliability clean

all: build

$(STAMP): host/pyproject.toml
	python3 -m venv .venv
	.venv/bin/pip install -q -e 'host[test]'
	touch $@

venv: $(STAMP)

generate: $(STAMP)
	$(PY) protocol/gen/generate.py

check-generated: $(STAMP)
	$(PY) protocol/gen/generate.py --check

build: $(STAMP)
	@bash tools/ensure-system-deps.sh
	cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
	cmake --build build -j$(JOBS)
	@if [ -x build/sim_harness/syncgraph-emu ]; then ln -sf "$(CURDIR)/build/sim_harness/syncgraph-emu" .venv/bin/syncgraph-emu; fi

test-cpp: build
	ctest --test-dir build --output-on-failure -j$(JOBS)

test-asan: $(STAMP)
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DSG_SANITIZE=ON >/dev/null
	cmake --build build-asan -j$(JOBS)
	ctest --test-dir build-asan --output-on-failure -j$(JOBS)

cross:
	bash tools/cross_check.sh

# Both ESP32 images configured and compiled against the real ESP-IDF (esp32c6),
# the core with the flags its float promise needs. Offline: $$IDF_PATH or the
# snapshot beside the repository (tools/idf_check.sh says which it used).
idf-check:
	bash tools/idf_check.sh

fuzz:
	bash tools/fuzz.sh $(FUZZ_SECONDS)

test-py: build
	$(PY) -m pytest

test: check-generated test-cpp test-asan cross idf-check fuzz test-py

demo: build
	.venv/bin/syncgraph demo --out out/demo

bench: build
	bash tools/bench.sh

# The full reliability campaign (every test at its full trial count); writes reliability-report.md.
reliability: build
	bash tools/reliability.sh --fuzz $(FUZZ_SECONDS)

# The core's unit tests the PlatformIO way (`pio test`), offline: PlatformIO
# from PyPI in .venv-pio, tool-scons from the SCons wheel, doctest from Debian.
# Not part of `make test` (a second build of the same tests, about 4 min).
pio-test:
	python3 -m venv .venv-pio
	.venv-pio/bin/pip install -q platformio
	PLATFORMIO_CORE_DIR=$(CURDIR)/.venv-pio/core PATH=$(CURDIR)/.venv-pio/bin:$$PATH bash firmware/esp32/pio-offline/setup-offline.sh
	cd firmware && PLATFORMIO_CORE_DIR=$(CURDIR)/.venv-pio/core ../.venv-pio/bin/pio test -e native-offline

clean:
	rm -rf build build-asan build-fuzz build-cross out
