# lampcap: `make demo` captures the bundled sample, `make test` runs the tests.
# Both set up .venv from the pinned requirements first; nothing needs installing by hand.

PYTHON ?= python3.11
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-$(shell cat requirements.txt requirements-dev.txt | cksum | cut -d' ' -f1)
SAMPLE ?= sample_blend/jumping_jacks
OUT ?= out

.PHONY: venv demo test test-all bench bench-accuracy sample clean

$(STAMP): requirements.txt requirements-dev.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements-dev.txt
	rm -f $(VENV)/.installed-*
	touch $@

venv: $(STAMP)

demo: venv
	$(PY) tools/demo.py --sample $(SAMPLE) --out $(OUT)

test: venv
	$(PY) -m pytest -q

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
wheels extension validate: venv
