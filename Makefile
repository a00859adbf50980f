# The two commands of the README, with everything they need set up on a fresh machine.
#
#   make demo   learn a tree for the default level (examples/testbed1.yaml) and render it
#   make test   install btc with its test tools (and the gym, cluster and lsp extras) and run the test suite
#
# Both create a virtualenv in $(VENV) (default .venv) and install graphviz's `dot` with apt-get
# when it is missing.

PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out
SEED ?= 1

.PHONY: demo test lint bench graphviz venv clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

venv: $(BIN)/python

graphviz:
	@command -v dot >/dev/null 2>&1 || { \
	  echo "installing graphviz (the dot binary) with apt-get"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq graphviz >/dev/null; }

demo: venv graphviz
	$(BIN)/python -m pip install --quiet .
	mkdir -p $(OUT)
	$(BIN)/btc learn examples/testbed1.yaml -o $(OUT)/mario.bt --seed $(SEED) --log $(OUT)/run.jsonl
	$(BIN)/btc render $(OUT)/mario.bt -o $(OUT)/mario.svg
	$(BIN)/btc run $(OUT)/mario.bt examples/testbed1.yaml
	@echo "learned tree: $(OUT)/mario.bt   picture: $(OUT)/mario.svg"

test: venv graphviz
	$(BIN)/python -m pip install --quiet '.[test,gym,cluster,lsp]'
	$(BIN)/pytest

lint: venv
	$(BIN)/python -m pip install --quiet '.[test]'
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

bench: venv
	$(BIN)/python -m pip install --quiet '.[test,gym,cluster,lsp]'
	for b in bench/*.py; do echo "== $$b"; $(BIN)/python $$b --quick || exit 1; done

clean:
	rm -rf $(OUT) build dist *.egg-info .pytest_cache
