/* MPS2 AN385 (Cortex-M3) / AN386 (Cortex-M4F) as QEMU models them: code in ZBT SSRAM1
   (4 MiB at 0), data, statics and the stack in ZBT SSRAM2/3 (4 MiB at 0x20000000). QEMU does
   not enforce sizes beyond these: the link does. The stack grows down from the top of RAM to the
   end of the statics (_stack_end, cortex-m-rt's default). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
