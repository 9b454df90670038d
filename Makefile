# lampcap: `make demo` captures the bundled sample, `make test` runs the tests.
# Both set up .venv from the pinned requirements first; nothing needs installing by hand.

PYTHON ?= python3.11
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-$(shell cat requirements.txt requirements-dev.txt | cksum | cut -d' ' -f1)
SAMPLE ?= sample_blend/jumping_jacks
OUT ?= out

.PHONY: venv demo test test-all test-blender-versions bench bench-accuracy sample clean

$(STAMP): requirements.txt requirements-dev.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements-dev.txt
	rm -f $(VENV)/.installed-*
	touch $@

venv: $(STAMP)

demo: venv
	$(PY) tools/demo.py --sample $(SAMPLE) --out $(OUT)

# The whole suite on Blender 5.0 (.venv), then the Blender-facing tests on the older LTS releases.
test: venv
	$(PY) -m pytest -q
	$(MAKE) --no-print-directory test-blender-versions

# Every supported Blender: the tests marked `blender` under bpy 4.2 LTS and 4.5 LTS, each in its
# own venv (.venv-bpy42, .venv-bpy45) from its pinned requirements-bpyNN.txt.
BPY_VERSIONS ?= 42 45

.venv-bpy%/.installed: requirements-bpy%.txt
	rm -rf .venv-bpy$*
	$(PYTHON) -m venv .venv-bpy$*
	.venv-bpy$*/bin/python -m pip install --quiet --upgrade pip
	.venv-bpy$*/bin/python -m pip install --quiet -r $<
	touch $@

test-blender-versions: $(foreach v,$(BPY_VERSIONS),.venv-bpy$(v)/.installed)
	@set -e; for v in $(BPY_VERSIONS); do \
		echo "== Blender-facing tests on $$(.venv-bpy$$v/bin/python -c 'import bpy; print("bpy", bpy.app.version_string)' 2>/dev/null)"; \
		.venv-bpy$$v/bin/python -m pytest -q -m blender; \
	done

bench: venv
	$(PY) tools/bench.py --out docs/BENCHMARKS.md

bench-accuracy: venv
	$(PY) tools/bench_accuracy.py --out docs/ACCURACY.md

sample: venv
	$(PY) tools/make_sample.py --out $(SAMPLE)

clean:
	rm -rf $(OUT) dist .pytest_cache

-include mk/extension.mk

# The extension targets (mk/extension.mk) need the venv's bpy for Blender's own build tool.
wheels extension dist validate: venv
