# ---------------------------------------------------------------------------
# Proof of absence of runtime errors (Frama-C Eva, -machdep x86_16):
#
#   make prove    `inclino prove`: a driver per generated block rendered from
#                 generated/manifest.json (templates/prove/), the kernels over
#                 their whole domain, the firmware parsers (firmware/prove/);
#                 prints the table (alarms, output intervals against the
#                 declared ranges, seconds), writes build/prove/prove.json and
#                 fails on any alarm or output outside its declared range.
# ---------------------------------------------------------------------------

# Frama-C with the Eva plug-in (Debian: frama-c-base)
DEBS += frama-c-base
PROVE_OUT = $(BUILD)/prove

.PHONY: prove
## prove: Frama-C Eva over every generated block, the kernels and the parsers (0 alarms)
prove: setup
	$(INCLINO) prove --out $(PROVE_OUT)

TEST_STEPS += prove
