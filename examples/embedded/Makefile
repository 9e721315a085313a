# The 1 kHz example for a Cortex-M4F: `make` exports the controller (single precision) of the
# paper's Case 2 at Ts = 1e-3 into generated/ and builds it with the stubbed HAL.
FOTSM ?= fotsm
CC = arm-none-eabi-gcc
CFLAGS = -std=c99 -Wall -Wextra -pedantic -Wconversion -Wdouble-promotion -Werror \
         -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2 -Igenerated
LDFLAGS = -specs=nosys.specs

control.elf: main.c hal_stub.c generated/controller.c
	$(CC) $(CFLAGS) main.c hal_stub.c generated/controller.c -o $@ $(LDFLAGS) -lm
	arm-none-eabi-size $@

generated/controller.c: case2_1khz.toml
	$(FOTSM) export-c case2_1khz.toml --name controller --precision single --out generated

# Processor in the loop: the same controller on an emulated Cortex-M4F (qemu-system-arm -M
# mps2-an386) in closed loop with the plant on the host; pil_report.txt is its report.
.PHONY: pil pil-real-loop clean
pil: case2_1khz.toml
	$(FOTSM) pil case2_1khz.toml --name controller --precision single --out pil > pil_report.txt
	cat pil_report.txt

# The same with Levant's differentiator, the regularised power and anti-windup, through a noisy
# sensor and a saturating actuator: what the real-loop options cost on the target.
pil-real-loop: case2_1khz_real_loop.toml
	$(FOTSM) pil case2_1khz_real_loop.toml --name controller --precision single --out pil-real-loop > pil_real_loop_report.txt
	cat pil_real_loop_report.txt

clean:
	rm -rf control.elf generated pil pil-real-loop
