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
	$(BIN)/bonebench analyze results/smoke

# The main job: the default study (resumes: finished runs are skipped), then the analysis
# (validation is cached). The report is results/$(STUDY)/report/report.html. A failed run
# does not stop the analysis (the report counts it), but make still exits non-zero.
reproduce: $(STAMP)
	$(BIN)/bonebench run studies/$(STUDY).toml --results results/$(STUDY); status=$$?; \
	$(BIN)/bonebench analyze results/$(STUDY) && exit $$status

bench: $(STAMP)
	$(BIN)/bonebench bench tracker
	$(BIN)/bonebench bench kinematics
	$(BIN)/bonebench bench simulate
	$(BIN)/bonebench bench optimizers

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
