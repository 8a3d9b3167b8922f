//! Plans `maps/02_002__288x288.png` on the MCU (see `isoc_mcu::plan_image!`).
#![no_std]
#![no_main]

isoc_mcu::plan_image!(m02_002__288x288);
