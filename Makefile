PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test doctest docs bench lint clean compile

$(BIN)/python:
	$(PY) -m venv $(VENV)

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --upgrade pip >/dev/null
	$(BIN)/pip install -e ".[dev,dask]"
	touch $(STAMP)

# compile every numba kernel once, ahead (cached on disk): the demo and the test workers then only load them
compile: $(STAMP)
	$(BIN)/biasedmin compile

demo: $(STAMP)
	$(BIN)/biasedmin compile
	$(BIN)/biasedmin demo --out demo_out --force

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/biasedmin compile
	$(BIN)/python -m pytest -n 2 --durations=15 tests
	$(BIN)/python -m pytest --doctest-modules src/biasedmin

# only the ``>>>`` examples of src/ (also part of `make test`)
doctest: $(STAMP)
	$(BIN)/python -m pytest --doctest-modules src/biasedmin

# the Sphinx site, built offline into docs/_build/html; the gallery (examples/) is executed during the build
docs: $(STAMP)
	$(BIN)/pip install -e ".[docs]" >/dev/null
	$(BIN)/biasedmin compile
	MPLBACKEND=Agg $(BIN)/python -m sphinx -b html -j 1 docs docs/_build/html

bench: $(STAMP)
	$(BIN)/pip install -e ".[bench]" >/dev/null
	$(BIN)/python -m benchmarks

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) demo_out docs/_build docs/api docs/auto_examples
