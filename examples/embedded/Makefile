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

clean:
	rm -rf control.elf generated
