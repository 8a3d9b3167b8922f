//! Plans `maps/03_001__640x640.png` on the MCU (see `isoc_mcu::plan_image!`).
#![no_std]
#![no_main]

isoc_mcu::plan_image!(m03_001__640x640);
