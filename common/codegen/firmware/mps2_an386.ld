/* buckrl processor-in-the-loop image for QEMU's mps2-an386 (Cortex-M4F): code and tables in
 * the board's 4 MiB SSRAM1 at 0, data, bss and a fixed stack in SSRAM2 at 0x20000000. The
 * budget of a real part (flash, RAM) is checked on the linked sizes by buckrl, not here. */
MEMORY
{
  FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4M
  RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(reset_handler)
SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text : { *(.text*) } > FLASH
  .rodata : { *(.rodata*) . = ALIGN(4); } > FLASH
  _sidata = LOADADDR(.data);
  .data : { _sdata = .; *(.data*) . = ALIGN(4); _edata = .; } > RAM AT > FLASH
  .bss (NOLOAD) : { _sbss = .; *(.bss*) *(COMMON) . = ALIGN(4); _ebss = .; } > RAM
  .stack (NOLOAD) : { . = ALIGN(8); _sstack = .; . = . + 8K; _estack = .; } > RAM
  /DISCARD/ : { *(.ARM.exidx*) }
}
