/* STM32F446RE: 512 KiB of flash in sectors 0-3 (16 KiB), 4 (64 KiB) and
   5-7 (128 KiB); 128 KiB of SRAM (SRAM1 112 KiB + SRAM2 16 KiB, contiguous).
   The program takes sectors 0-5 (256 KiB); sectors 6 and 7 (0x08040000,
   256 KiB) hold the calibration store (sequential-storage's map over two
   128 KiB pages: src/board.rs, STORE_RANGE). The budgets the firmware must
   hold are checked by `handctl bench target` (docs/performance.md). */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
