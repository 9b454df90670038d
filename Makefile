# lampcap: `make demo` captures the bundled sample, `make test` runs the tests.
# Both set up their venvs from the pinned requirements first; nothing needs installing by hand
# but Python 3.11 and 3.13 (mk/python.mk says how they are found).

include mk/python.mk

VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-$(shell cat requirements.txt requirements-dev.txt | cksum | cut -d' ' -f1)
SAMPLE ?= sample_blend/jumping_jacks
OUT ?= out

.PHONY: venv venvs demo test test-blender-versions bench bench-accuracy sample clean

# .venv: Blender 5.0 (bpy 5.0.1, Python 3.11) with the tools' extras (requirements-dev.txt).
$(STAMP): requirements.txt requirements-dev.txt
	$(call need_python,3.11,$(PYTHON311))
	$(PYTHON311) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements-dev.txt
	rm -f $(VENV)/.installed-*
	touch $@

venv: $(STAMP)

demo: venv
	$(PY) tools/demo.py --sample $(SAMPLE) --out $(OUT)

# The whole suite on Blender 5.0 (.venv), then the Blender-facing tests on the other releases,
# two at a time (each is one process; on 2 cores that halves their time). The venvs are made two
# at a time too: their downloads overlap.
test:
	$(MAKE) --no-print-directory -j2 venvs
	$(PY) -m pytest -q
	$(MAKE) --no-print-directory -j2 -O test-blender-versions

# The other supported Blenders: the tests marked `blender` under bpy 4.2 LTS, 4.5 LTS, 5.2 LTS
# and 5.3, each in its own venv (.venv-bpyNN) from its pinned requirements-bpyNN.txt. bpy is
# built for one Python: 4.2 to 5.0 for 3.11, 5.1 and later for 3.13.
BPY_VERSIONS ?= 42 45 52 53
BPY_VENVS := $(foreach v,$(BPY_VERSIONS),.venv-bpy$(v)/.installed)
bpy_python_version = $(if $(filter 4% 50,$(1)),3.11,3.13)
bpy_python = $(if $(filter 4% 50,$(1)),$(PYTHON311),$(PYTHON313))

.venv-bpy%/.installed: requirements-bpy%.txt
	$(call need_python,$(call bpy_python_version,$*),$(call bpy_python,$*))
	rm -rf .venv-bpy$*
	$(call bpy_python,$*) -m venv .venv-bpy$*
	.venv-bpy$*/bin/python -m pip install --quiet --upgrade pip
	.venv-bpy$*/bin/python -m pip install --quiet -r $<
	touch $@

# Every venv `make test` uses; with -j2 they download side by side.
venvs: $(STAMP) $(BPY_VENVS)

# One target per Blender, so `make -j2 -O test` runs two of them side by side (the 5.0 suite runs
# first, alone: it fetches the extension's wheels the others' tests use).
test-blender-versions: $(foreach v,$(BPY_VERSIONS),test-bpy$(v))

test-bpy%: .venv-bpy%/.installed
	@echo "== Blender-facing tests on $$(.venv-bpy$*/bin/python -c 'import bpy; print("bpy", bpy.app.version_string)' 2>/dev/null)"
	.venv-bpy$*/bin/python -m pytest -q -m blender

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
