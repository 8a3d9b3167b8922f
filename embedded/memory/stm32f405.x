/* STM32F405xG: 1 MiB flash at 0x08000000, 128 KiB SRAM (SRAM1 + SRAM2) at 0x20000000 holding
   the workspace, and the 64 KiB core-coupled RAM at 0x10000000 holding the waypoints and the
   stack (CCM is not reachable by DMA, which neither needs). The link fails when the statics do
   not fit; the stack's budget is what the CCM has left, checked against the painted high-water
   measured under QEMU (the same code on the MPS2 layout: scripts/mcu.sh). */
MEMORY
{
  FLASH  : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM    : ORIGIN = 0x20000000, LENGTH = 128K
  CCMRAM : ORIGIN = 0x10000000, LENGTH = 64K
}
_stack_start = ORIGIN(CCMRAM) + LENGTH(CCMRAM);
_stack_end = __eccmbss;

/* The plan's waypoint buffer goes to the CCM beside the stack (`.ccmbss`, zeroed by the image
   before use: cortex-m-rt zeroes .bss only); the stack grows down to its end. */
SECTIONS
{
  .ccmbss (NOLOAD) : ALIGN(4)
  {
    *(.ccmbss .ccmbss.*);
    . = ALIGN(4);
    __eccmbss = .;
  } > CCMRAM
} INSERT AFTER .uninit;
