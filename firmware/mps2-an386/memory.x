/* QEMU mps2-an386 (Arm MPS2 FPGA image AN386: Cortex-M4 with FPU).
   Code runs from ZBT SSRAM1 at 0x0, data from ZBT SSRAM2 at 0x20000000.
   The lengths are link limits, smaller than the 4 MiB each that the board
   has; the budgets the firmware must hold are tighter and are checked on
   the built ELF by `handctl bench target` (flash 160 KiB, static RAM 16 KiB,
   stack 16 KiB: docs/performance.md). The stack's bounds come from the
   linker symbols `_ram_start`, `_stack_end` and `_stack_start`. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
