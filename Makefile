# Set-up contract: `make demo` and `make test` each create .venv when missing,
# install torch==2.13.0 (the CPU build on these machines) first, then the project.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
UV := $(VENV)/bin/uv
TEST_EXTRAS := test,dino,rl,dist,record
DEMO_OUT ?= runs/demo

.PHONY: demo lint test test-slow clean-venv

$(PY):
	$(PYTHON) -m venv $(VENV)

# uv installs torch and the project (docs/setup.md: the same versions as pip, in a
# fraction of the time). uv reads no pip configuration: if it fails (say, a mirror only pip is
# set up for), or cannot be installed at all, pip installs.
$(VENV)/.uv: | $(PY)
	$(PIP) install -q "uv>=0.5" || echo "uv could not be installed; pip installs torch and the project"
	touch $@

# torch==2.13.0 before the project: pip finds the wheel (its configuration knows where the CPU
# build lies; on these machines a local folder that uv does not look in), uv installs it from there,
# byte-compiled on every core (pip alone took about 1.5 times as long, docs/setup.md). Else pip installs it.
$(VENV)/.torch: $(VENV)/.uv
	rm -rf $(VENV)/.wheels
	{ $(PIP) download -q --no-deps -d $(VENV)/.wheels torch==2.13.0 && \
	  $(UV) pip install -q --compile-bytecode --python $(PY) --find-links $(VENV)/.wheels torch==2.13.0; } || \
	  $(PIP) install -q torch==2.13.0
	rm -rf $(VENV)/.wheels
	touch $@

# $(call install,REQUIREMENT): uv, else pip. uv byte-compiles what it installs (--compile-bytecode),
# as pip does by default: where PYTHONDONTWRITEBYTECODE is set (it is on these machines), Python
# writes no .pyc itself, so every process (xdist workers, spawned trial workers, Ray's, each CLI
# run) would otherwise compile numpy, scipy, numba, ray... from source again (docs/setup.md)
install = $(UV) pip install -q --compile-bytecode --python $(PY) -e $(1) || $(PIP) install -q -e $(1)

$(VENV)/.core: pyproject.toml $(VENV)/.torch
	$(call install,.)
	touch $@

$(VENV)/.test: pyproject.toml $(VENV)/.torch
	$(call install,".[$(TEST_EXTRAS)]")
	touch $@ $(VENV)/.core

demo: $(VENV)/.core
	$(VENV)/bin/go2trav reproduce --quick --overwrite --out $(DEMO_OUT)

# layer rules (import-linter contracts in pyproject.toml), ruff lint and ruff format
lint: $(VENV)/.test
	$(VENV)/bin/lint-imports
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

# pytest-xdist: one worker per core (-n auto), idle workers take queued tests (worksteal)
test: lint
	$(PY) -m pytest -q -n auto --dist worksteal

test-slow: $(VENV)/.test
	$(PY) -m pytest -q -m slow

clean-venv:
	rm -rf $(VENV)
