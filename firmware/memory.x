/* QEMU mps2-an386 (Arm MPS2 FPGA image AN386: Cortex-M4 with FPU).
   Code runs from ZBT SSRAM1 at 0x0, data from ZBT SSRAM2 at 0x20000000.
   The lengths are the project's budgets, smaller than the 4 MiB each that
   the board has, so that outgrowing them fails the link. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
