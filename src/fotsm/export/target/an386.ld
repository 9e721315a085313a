/* The memory map of the Arm MPS2 board with the AN386 FPGA image (a Cortex-M4F), as QEMU's
 * `-M mps2-an386` models it: 4 MiB of ZBT SSRAM 1 at 0x00000000 holds the vector table, the code
 * and the constants; 4 MiB of ZBT SSRAM 2/3 at 0x20000000 the data, the bss, newlib's heap and
 * the stack (64 KiB, at the top). Used by fotsm's processor-in-the-loop firmware (fotsm pil). */
MEMORY
{
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(Reset_Handler)
__stack_size = 64K;

SECTIONS
{
    .text :
    {
        KEEP(*(.vectors))
        *(.text*)
        *(.rodata*)
        . = ALIGN(4);
    } > CODE

    .ARM.exidx : { *(.ARM.exidx*) } > CODE

    __data_load = LOADADDR(.data);
    .data :
    {
        __data_start = .;
        *(.data*)
        . = ALIGN(4);
        __data_end = .;
    } > RAM AT > CODE

    .bss (NOLOAD) :
    {
        __bss_start = .;
        *(.bss*)
        *(COMMON)
        . = ALIGN(4);
        __bss_end = .;
    } > RAM

    /* newlib's sbrk grows the heap from `end` (stdio's buffers); the controller allocates nothing. */
    .heap (NOLOAD) :
    {
        . = ALIGN(8);
        end = .;
        . = ORIGIN(RAM) + LENGTH(RAM) - __stack_size;
    } > RAM

    .stack (NOLOAD) :
    {
        __stack_limit = .;
        . += __stack_size;
        __stack_top = .;
    } > RAM
}
