# ParetoLane: two commands do everything on a fresh machine.
#   make demo   the main job (sets up when needed, then runs `paretolane demo`)
#   make test   the test suite (sets up when needed, then lint + pytest)
SHELL := /bin/bash
IN_ENV := scripts/in_env.sh

.PHONY: setup demo test test-slow test-all lint format shell clean help mutation

help:
	@echo "make demo    run the main job (set-up included)"
	@echo "make test    run lint and the test suite but its slow tests (set-up included)"
	@echo "make test-slow  the slow tests alone (graph runs, campaigns); make test-all  everything"
	@echo "make shell   an interactive shell inside the environment"
	@echo "make mutation  mutation testing of the formula modules (hours; report in runs/mutation/)"
	@echo "make lint    ruff check + format check"
	@echo "make format  ruff format + autofix"
	@echo "make clean   remove .venv and the colcon build"

setup:
	@scripts/setup.sh

demo: setup
	@$(IN_ENV) paretolane demo $(ARGS)

# pytest-xdist workers: the DDS tests lease private domains, so they run side by side
PYTEST_WORKERS ?= 2
# `make test`: all but the tests marked slow (the graph runs, campaigns, floods); CI runs both
test: setup lint
	@$(IN_ENV) python -m pytest -n $(PYTEST_WORKERS) --dist loadgroup -m "not slow" $(PYTEST_ARGS)

test-slow: setup
	@$(IN_ENV) python -m pytest -n $(PYTEST_WORKERS) --dist loadgroup -m slow $(PYTEST_ARGS)

test-all: setup lint
	@$(IN_ENV) python -m pytest -n $(PYTEST_WORKERS) --dist loadgroup $(PYTEST_ARGS)

# not part of `make test`: mutates the sources in place; MODULES="src/.../x.py" for one
mutation: setup
	@scripts/mutation.sh $(MODULES)

lint: setup
	@$(IN_ENV) ruff check src tests
	@$(IN_ENV) ruff format --check src tests

format: setup
	@$(IN_ENV) ruff format src tests
	@$(IN_ENV) ruff check --fix src tests

shell: setup
	@bash --rcfile <(echo '[ -f ~/.bashrc ] && source ~/.bashrc; source scripts/env.sh; PS1="(paretolane) $$PS1"') -i

clean:
	rm -rf .venv ros_ws/build ros_ws/install ros_ws/log ros_ws/build.log
