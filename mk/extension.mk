# The Blender extension: wheels it bundles, the per-platform zips, and their validation.
# Included by the Makefile; uses the venv's Python (the bpy wheel carries Blender's extension tool).

PY ?= .venv/bin/python
PIP ?= $(PY) -m pip
DIST ?= dist
VERSION := $(shell sed -n 's/^version = "\(.*\)"/\1/p' blender_manifest.toml)

# Exactly the wheels blender_manifest.toml lists, per platform (numpy ships inside Blender).
# OpenCV's wheels are abi3 (any CPython 3); SciPy's are built for CPython 3.11, Blender's Python.
OPENCV := opencv_contrib_python_headless-4.11.0.86-cp37-abi3
SCIPY := scipy-1.14.1-cp311-cp311
WHEELS_linux_x64 := \
	wheels/$(OPENCV)-manylinux_2_17_x86_64.manylinux2014_x86_64.whl \
	wheels/$(SCIPY)-manylinux_2_17_x86_64.manylinux2014_x86_64.whl
WHEELS_windows_x64 := wheels/$(OPENCV)-win_amd64.whl wheels/$(SCIPY)-win_amd64.whl
WHEELS_macos_arm64 := wheels/$(OPENCV)-macosx_13_0_arm64.whl wheels/$(SCIPY)-macosx_12_0_arm64.whl
WHEELS_macos_x64 := wheels/$(OPENCV)-macosx_13_0_x86_64.whl wheels/$(SCIPY)-macosx_10_13_x86_64.whl
EXT_WHEELS := $(WHEELS_linux_x64) $(WHEELS_windows_x64) $(WHEELS_macos_arm64) $(WHEELS_macos_x64)
PLATFORMS := linux_x64 windows_x64 macos_arm64 macos_x64
EXT_ZIPS := $(foreach p,$(PLATFORMS),$(DIST)/lampcap-$(VERSION)-$(p).zip)

# pip's platform tag for each wheel pair (pip picks the wheel it would install there).
PIP_PLATFORM_linux_x64 := manylinux2014_x86_64
PIP_PLATFORM_windows_x64 := win_amd64
PIP_PLATFORM_macos_arm64 := macosx_13_0_arm64
PIP_PLATFORM_macos_x64 := macosx_13_0_x86_64

# Blender's own extension CLI (the same code as `blender --command extension ...`).
BLENDER_EXT = $(shell $(PY) -c "import os, bpy; print(os.path.join(bpy.utils.system_resource('SCRIPTS'), 'addons_core', 'bl_pkg', 'cli', 'blender_ext.py'))")

.PHONY: wheels extension dist validate

wheels: $(EXT_WHEELS)

define platform_wheels
$$(WHEELS_$(1)) &:
	$$(PIP) download --no-deps --only-binary=:all: --dest wheels \
		--platform $$(PIP_PLATFORM_$(1)) --python-version 3.11 --implementation cp \
		opencv-contrib-python-headless==4.11.0.86 scipy==1.14.1
endef
$(foreach p,$(PLATFORMS),$(eval $(call platform_wheels,$(p))))

# One zip per platform, each with only its own wheels: Blender's tool, --split-platforms.
dist: $(EXT_WHEELS)
	mkdir -p $(DIST)
	$(PY) "$(BLENDER_EXT)" build --source-dir . --output-dir $(DIST) --split-platforms

extension: dist

validate: dist
	$(PY) "$(BLENDER_EXT)" validate .
	for zip in $(EXT_ZIPS); do $(PY) "$(BLENDER_EXT)" validate $$zip || exit 1; done
