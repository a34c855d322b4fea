# bindings/bindings.mk - Python bindings, included by the root Makefile.
#
#   make python        install ./bindings into the project venv ($(VENV)); re-installs
#                      when a C source, the header or a binding source changes
#   make test-python   run the Python tests (tests/python) through that venv
#
# Uses from the root Makefile: VENV, PY, LIB_SRC, LIB_A, INCLUDE, $(VENV)/.ok, deps-check.
# pip builds with --no-build-isolation: cffi/setuptools/wheel come from
# bindings/requirements-dev.txt (already in the venv), so no download at build time.

PY_BIND_SRC   := $(wildcard bindings/mpm/*.py bindings/mpm/*/*.py) bindings/mpm_build.py bindings/setup.py \
                 bindings/pyproject.toml bindings/MANIFEST.in
PY_BIND_STAMP := $(VENV)/.mpm-bindings

$(PY_BIND_STAMP): $(VENV)/.ok $(PY_BIND_SRC) $(LIB_SRC) $(wildcard libmpm/src/*.h) $(INCLUDE)/mpm.h | deps-check
	$(PY) -m pip uninstall -q -y libmpm 2>/dev/null || true  # the same package under its earlier name
	$(PY) -m pip install -q --no-build-isolation --force-reinstall --no-deps ./bindings
	touch $@

python: $(PY_BIND_STAMP)

# $(LIB_A): the C-vs-Python parity test also links tests/python/c_scene.c against it.
test-python: $(PY_BIND_STAMP) $(LIB_A)
	$(PY) -m pytest -q -p no:cacheprovider tests/python

.PHONY: python test-python
