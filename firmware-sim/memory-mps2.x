/* QEMU mps2-an386 (Cortex-M4F): code SSRAM at 0x0000_0000, data SSRAM at 0x2000_0000 (4 MiB
 * each). The regions are cut to the firmware's budget (flash 128 KiB, RAM 64 KiB) so that the
 * linker refuses a firmware that does not fit, and the stack (top of RAM) is measured inside it. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 128K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
