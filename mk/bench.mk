# mk/bench.mk: benchmarks, scripts under bench/ that print figures (never
# timed asserts). The others run as `.venv/bin/python bench/<name>.py`.

.PHONY: firmware-size
## firmware-size: flash/RAM of the firmware (avr-gcc size proxy, bench/firmware_size.py)
firmware-size: setup
	$(VENV)/bin/python bench/firmware_size.py
