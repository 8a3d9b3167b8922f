//! Plans `maps/02_003__300x300.png` on the MCU (see `isoc_mcu::plan_image!`).
#![no_std]
#![no_main]

isoc_mcu::plan_image!(m02_003__300x300);
