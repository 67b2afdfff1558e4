# The two commands of the README:  make demo  and  make test.
# Both go through `make build`, which installs what is missing and builds the workspace.
SHELL := /bin/bash
ROOT := $(CURDIR)
ENV := source $(ROOT)/env.sh
PY := $(ROOT)/.venv/bin/python

.PHONY: build demo test check lint bench rviz-shot clean help

help:
	@echo "make demo   run task1_v1 headless on defaults and print its score"
	@echo "make test   lint, unit tests, gtests, rostests (one pytest summary; what CI runs)"
	@echo "make check  lint, unit tests and gtests without ROS nodes (the edit loop)"
	@echo "make bench  benchmarks (BENCH=sim|... ARGS=...), tables into docs/benchmarks.md"
	@echo "make build  install what is missing and catkin_make (Release)"
	@echo "make rviz-shot  RViz watching task1_v1, headless: docs/rviz.png (installs rviz, xvfb)"

build:
	@bash scripts/setup.sh

demo: build
	@$(ENV) && python -m euroc_eval.demo $(ARGS)

lint: build
	@$(ENV) && bash scripts/lint.sh

# Unit tests, gtests and rostests in one pytest run; rostest results are collected
# into it by tests/conftest.py so that pytest's closing line counts everything.
test: build
	@$(ENV) && bash scripts/lint.sh && python -m pytest $(PYTEST_ARGS)

# The edit loop: lint, the ROS-free tests of every package and the gtests, no rostest.
check: build
	@$(ENV) && bash scripts/lint.sh && python -m pytest src tests -m "not integration" $(PYTEST_ARGS)

bench:
	@bash scripts/setup.sh --bench
	@$(ENV) && python -m euroc_eval.bench $(BENCH) $(ARGS)

# RViz on a running task under a virtual X server; the screenshot goes to docs/rviz.png.
rviz-shot:
	@bash scripts/setup.sh --rviz
	@$(ENV) && python -m euroc_eval.rviz_shot $(ARGS)

clean:
	rm -rf build devel .stamps
