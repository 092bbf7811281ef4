/* QEMU mps2-an386 (Cortex-M4F): see DESIGN.md section 8. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
