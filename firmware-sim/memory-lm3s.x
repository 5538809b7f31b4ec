/* QEMU lm3s6965evb run with -cpu cortex-m0: 256 KiB flash at 0x0000_0000, 64 KiB SRAM at
 * 0x2000_0000 (the chip's real sizes). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
