# bonebench: every target sets up .venv from nothing first (python3 -m venv + pip install).
VENV   := .venv
PY     := $(VENV)/bin/python
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
STUDY  ?= default

.PHONY: install test lint smoke reproduce bench clean

$(STAMP): pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

test: lint
	$(BIN)/pytest
	$(MAKE) smoke

# The whole pipeline on the tiny body: every built-in optimizer, two seeds (a few minutes).
# A fresh results/smoke each time, so CI always runs it from the start.
smoke: $(STAMP)
	rm -rf results/smoke
	$(BIN)/bonebench run studies/smoke.toml --results results/smoke

# The main job. Until the runner and the analysis land (issues 4 and 5) it makes the
# default-profile synthetic datasets and a picture of each; reruns skip what exists.
reproduce: $(STAMP)
	$(BIN)/bonebench simulate --dataset all --profile default --out results/$(STUDY)/recordings
	$(BIN)/bonebench show results/$(STUDY)/recordings/sheep/sheep_00.npz --out results/$(STUDY)/sheep_00.png
	$(BIN)/bonebench show results/$(STUDY)/recordings/female/female_00.npz --out results/$(STUDY)/female_00.png
	$(BIN)/bonebench show results/$(STUDY)/recordings/male/male_00.npz --out results/$(STUDY)/male_00.png

bench: $(STAMP)
	$(BIN)/bonebench bench tracker
	$(BIN)/bonebench bench kinematics
	$(BIN)/bonebench bench simulate
	$(BIN)/bonebench bench optimizers

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
