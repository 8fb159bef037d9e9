# The two entry points of the README. Both run the idempotent set-up first.
.PHONY: setup demo test lint bench clean lerobot-env

setup:
	@bash scripts/setup.sh

demo: setup
	@.venv/bin/telemoma demo

test: setup
	@bash scripts/test.sh

lint: setup
	@.venv/bin/ruff check python tests
	@.venv/bin/vermin -q --no-tips --violations -t=3.8- python

# optional: LeRobot's own loader in .venv-lerobot, for tests/test_export_lerobot.py (~6 GB)
lerobot-env:
	@bash scripts/lerobot-env.sh

clean:
	rm -rf build .venv python/telemoma/msgs/_generated
