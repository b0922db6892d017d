/* QEMU's mps2-an386 (Arm MPS2 board, AN386 image, Cortex-M4F): ZBT SSRAM1
   (4 MB at 0x0000_0000) holds the image and the vector table, ZBT SSRAM2/3
   (4 MB at 0x2000_0000) is the RAM. The stack starts at the top of RAM. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
