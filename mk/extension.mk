# The Blender extension: wheels it bundles, the zip, and its validation.
# Included by the Makefile; uses the venv's Python (bpy==5.0.1 carries Blender's extension tool).

PY ?= .venv/bin/python
PIP ?= $(PY) -m pip
DIST ?= dist

# Exactly the wheels blender_manifest.toml lists (numpy ships inside Blender).
EXT_WHEELS := \
	wheels/opencv_contrib_python_headless-4.11.0.86-cp37-abi3-manylinux_2_17_x86_64.manylinux2014_x86_64.whl \
	wheels/scipy-1.14.1-cp311-cp311-manylinux_2_17_x86_64.manylinux2014_x86_64.whl
EXT_ZIP := $(DIST)/lampcap-$(shell sed -n 's/^version = "\(.*\)"/\1/p' blender_manifest.toml).zip

# Blender's own extension CLI (the same code as `blender --command extension ...`).
BLENDER_EXT = $(shell $(PY) -c "import os, bpy; print(os.path.join(bpy.utils.system_resource('SCRIPTS'), 'addons_core', 'bl_pkg', 'cli', 'blender_ext.py'))")

.PHONY: wheels extension validate

wheels: $(EXT_WHEELS)

$(EXT_WHEELS) &:
	$(PIP) download --no-deps --only-binary=:all: --dest wheels \
		--platform manylinux2014_x86_64 --python-version 3.11 --implementation cp \
		opencv-contrib-python-headless==4.11.0.86 scipy==1.14.1

extension: $(EXT_WHEELS)
	mkdir -p $(DIST)
	$(PY) "$(BLENDER_EXT)" build --source-dir . --output-dir $(DIST)

validate: extension
	$(PY) "$(BLENDER_EXT)" validate .
	$(PY) "$(BLENDER_EXT)" validate $(EXT_ZIP)
