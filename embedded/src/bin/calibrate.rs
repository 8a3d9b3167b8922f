//! Checks the instruction counter against a loop of known length: 10 000 000 rounds of
//! `subs; bne` are 20 000 000 instructions (plus a handful around them).
#![no_std]
#![no_main]

use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::{debug, hprintln};
use isoc_mcu::clock;

/// Rounds of the loop.
const ROUNDS: u32 = 10_000_000;

#[entry]
fn main() -> ! {
    let mut cp = cortex_m::Peripherals::take().expect("core peripherals");
    clock::start(&mut cp.SYST);
    let t0 = clock::instructions();
    // SAFETY: a register-only loop.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {n}, {n}, #1",
            "bne 2b",
            n = inout(reg) ROUNDS => _,
            options(nomem, nostack)
        );
    }
    let n = clock::instructions() - t0;
    hprintln!("calibrate: expected={} instructions={}", 2 * u64::from(ROUNDS), n);
    debug::exit(debug::EXIT_SUCCESS);
    loop {}
}

#[exception]
fn SysTick() {
    clock::on_systick();
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {}
}
