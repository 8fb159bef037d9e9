# The two entry points of the README. Both run the idempotent set-up first.
.PHONY: setup demo test lint bench clean

setup:
	@bash scripts/setup.sh

demo: setup
	@.venv/bin/telemoma demo

test: setup
	@bash scripts/test.sh

lint: setup
	@.venv/bin/ruff check python tests
	@.venv/bin/vermin -q --no-tips --violations -t=3.8- python

clean:
	rm -rf build .venv .venv38 python/telemoma/msgs/_generated
