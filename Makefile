# bonebench: every target sets up .venv from nothing first (python3 -m venv + pip install).
# (compat mode: the project root on sys.path, so PYTHONPATH=<another checkout> runs that checkout)
VENV   := .venv
PY     := $(VENV)/bin/python
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
STUDY  ?= default

.PHONY: install test lint smoke reproduce reproduce-mf reproduce-surrogate bench fit-real clean

# DEHB 0.1.2 (the newest) declares numpy<2, which would take numpy back a major version;
# its code runs on numpy 2 (the plugin contract checks it), so it is installed without its
# dependencies, all ours already but loguru (optimizers/differential_hyperband.py).
$(STAMP): pyproject.toml Makefile
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e ".[test]" --config-settings editable_mode=compat
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps "dehb==0.1.2" "loguru>=0.5.3"
	touch $(STAMP)

install: $(STAMP)

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# two pytest-xdist workers, one per core (tests/README.md, "Running")
test: lint
	$(BIN)/pytest -n 2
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

# The multi-fidelity optimizers against SMAC and TPE (studies/multifidelity.toml).
reproduce-mf:
	$(MAKE) reproduce STUDY=multifidelity

# The default study's Eq. 4 sets on a surrogate learned from results/default (run
# make reproduce first): studies/surrogate.toml.
reproduce-surrogate: $(STAMP)
	$(BIN)/bonebench surrogate build results/default --out results/surrogate.pkl
	$(MAKE) reproduce STUDY=surrogate

bench: $(STAMP)
	$(BIN)/bonebench bench tracker
	$(BIN)/bonebench bench kinematics
	$(BIN)/bonebench bench simulate
	$(BIN)/bonebench bench optimizers

# The human template fitted to the real recordings in ../shared/data/real (one fit per
# subject; CMU subject 85 is in two files), then each file tracked with its subject's fit,
# degraded (10% occlusion bursts, two ghosts per frame), and scored. Each fit resumes.
REAL := ../shared/data/real
FIT  := $(BIN)/bonebench fit --template human_male --quiet
fit-real: $(STAMP)
	$(FIT) --recordings $(REAL)/85_02.c3d $(REAL)/85_12.c3d --budget-frames 1200000 --out results/fit-real/85
	$(FIT) --recordings $(REAL)/01_01.c3d --budget-frames 300000 --out results/fit-real/01
	$(FIT) --recordings $(REAL)/cmu_02_05.c3d --budget-frames 300000 --out results/fit-real/02
	$(FIT) --recordings $(REAL)/HDM_mm_01-02_03_120.c3d --budget-frames 300000 --out results/fit-real/hdm05-mm
	$(FIT) --recordings $(REAL)/cmu_dribble_shoot_basketball.c3d --budget-frames 300000 --out results/fit-real/dribble
	$(BIN)/bonebench validate-real --fits results/fit-real --seed 0 1 2

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
