# Set-up and everyday commands. Everything goes into .venv; torch is pinned by
# constraints.txt to the CPU build that lies on local disk (never a CUDA download).
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
PIP     := $(BIN)/pip install -c constraints.txt
STAMP   := $(VENV)/.installed
DEMO_DIR ?= demo-output

.PHONY: install demo test lint clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

$(STAMP): pyproject.toml constraints.txt | $(BIN)/python
	$(PIP) -q torch==2.13.0
	$(PIP) -q -e '.[sim,dev]'
	@# an environment that had opencv-python-headless keeps it beside the contrib build,
	@# and the two share cv2/: reinstall the contrib build alone when ximgproc is missing
	$(BIN)/python -c "import cv2.ximgproc" 2>/dev/null || { \
	  $(BIN)/pip uninstall -y -q opencv-python-headless opencv-contrib-python-headless; \
	  $(PIP) -q opencv-contrib-python-headless; }
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/c2fspace demo --out $(DEMO_DIR)

test: $(STAMP)
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check src tests
	$(BIN)/ruff format --check src tests

clean:
	rm -rf $(VENV) $(DEMO_DIR) .pytest_cache build src/*.egg-info
