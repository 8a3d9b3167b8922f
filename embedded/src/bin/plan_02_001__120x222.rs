//! Plans `maps/02_001__120x222.png` on the MCU (see `isoc_mcu::plan_image!`).
#![no_std]
#![no_main]

isoc_mcu::plan_image!(m02_001__120x222);
