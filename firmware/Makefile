# Atmega328p seat controller: firmware (avr-gcc), host unit-test build (gcc) and the
# simavr processor-in-the-loop harness (gcc + libsimavr). See docs/firmware.md.
#
#   make [BUILD=dir] [PYTHON=python3] [MUSCLE=fit.json] [RATE_HZ=1000]
#
# builds, for both variants of the inverse muscle model (expf, table):
#   $(BUILD)/<variant>/firmware.elf   the firmware, with its flash and RAM from avr-size
#   $(BUILD)/<variant>/host_step      the same control step built for the host
# and $(BUILD)/pil_harness. The generated headers (pam_params.h from the muscle and profile,
# pam_table.h from `pamident map -o table.h`) are written into $(BUILD) on every build.

PYTHON   ?= python3
BUILD    ?= build
MUSCLE   ?=
F_CPU    ?= 16000000
RATE_HZ  ?= 1000
MCU      := atmega328p
# lookup table of the table variant: force 0..TABLE_FORCE_MAX N, z within +-TABLE_Z_MAX mm
TABLE_FORCE_MAX ?= 650
TABLE_N_FORCE   ?= 27
TABLE_Z_MAX     ?= 50
TABLE_N_Z       ?= 51

AVR_CC    ?= avr-gcc
AVR_SIZE  ?= avr-size
HOST_CC   ?= cc
AVR_FLAGS := -mmcu=$(MCU) -Os -std=c99 -Wall -Wextra -DF_CPU=$(F_CPU)UL -DPAM_RATE_HZ=$(RATE_HZ)UL
# -std=c99 (not gnu99) keeps the host compiler from contracting a*b+c into an FMA, which
# the AVR has not: host and chip must round the same operations
HOST_FLAGS := -O2 -std=c99 -Wall -Wextra -ffp-contract=off
MUSCLE_ARG := $(if $(MUSCLE),--muscle $(MUSCLE))

SRC := src/pam_control.c src/pam_control.h
VARIANTS := expf table

.PHONY: all headers firmware host harness size clean FORCE

all: firmware host harness size

headers: $(BUILD)/pam_params.h $(BUILD)/pam_table.h

$(BUILD)/pam_params.h: FORCE
	@mkdir -p $(BUILD)
	$(PYTHON) -m pamident.firmware.params -o $@ $(MUSCLE_ARG)

$(BUILD)/pam_table.h: FORCE
	@mkdir -p $(BUILD)
	$(PYTHON) -c 'import sys; from pamident.cli import main; sys.exit(main())' map -o $@ $(MUSCLE_ARG) --force-max $(TABLE_FORCE_MAX) \
		--n-force $(TABLE_N_FORCE) --z-max $(TABLE_Z_MAX) --n-z $(TABLE_N_Z) > /dev/null

firmware: $(foreach v,$(VARIANTS),$(BUILD)/$(v)/firmware.elf)
host: $(foreach v,$(VARIANTS),$(BUILD)/$(v)/host_step)
harness: $(BUILD)/pil_harness

$(BUILD)/%/firmware.elf: $(SRC) src/main.c $(BUILD)/pam_params.h $(BUILD)/pam_table.h
	@mkdir -p $(dir $@)
	$(AVR_CC) $(AVR_FLAGS) -DPAM_INVERSE_$(shell echo $* | tr a-z A-Z) -Isrc -I$(BUILD) \
		src/main.c src/pam_control.c -o $@ -lm

$(BUILD)/%/host_step: $(SRC) host/host_step.c $(BUILD)/pam_params.h $(BUILD)/pam_table.h
	@mkdir -p $(dir $@)
	$(HOST_CC) $(HOST_FLAGS) -DPAM_HOST_CR_EXPF -DPAM_INVERSE_$(shell echo $* | tr a-z A-Z) \
		-Isrc -I$(BUILD) host/host_step.c src/pam_control.c -o $@ -lm

$(BUILD)/pil_harness: pil/pil_harness.c
	@mkdir -p $(BUILD)
	$(HOST_CC) -O2 -std=gnu99 -Wall $$(pkg-config --cflags simavr 2>/dev/null || echo -I/usr/include/simavr) \
		$< -o $@ -lsimavr

size: firmware
	@for v in $(VARIANTS); do echo "$$v:"; $(AVR_SIZE) -A $(BUILD)/$$v/firmware.elf | grep -E '^\.(text|data|bss) '; done

clean:
	rm -rf $(BUILD)

FORCE:
