/* QEMU netduinoplus2 (STM32F405RG, Cortex-M4F at 168 MHz): 1 MiB flash at 0x0800_0000 and SRAM
 * at 0x2000_0000 (QEMU 7.2 maps 192 KiB there, newer QEMU 128 KiB SRAM + 64 KiB CCM elsewhere, so
 * only the first 128 KiB is used and the image runs on both). Flash is cut to the 128 KiB budget
 * so that the linker refuses a firmware that does not fit. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 128K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
