//! Instructions executed, read from SysTick. QEMU 7.2 models no DWT cycle counter; under
//! `-icount shift=0` every instruction advances virtual time by 1 ns, and SysTick, clocked from
//! the processor clock ([`SYSCLK_HZ`], the MPS2 boards' 25 MHz), then counts one tick per
//! [`NS_PER_TICK`] instructions. Wraps of the 24-bit counter are counted in the SysTick
//! exception. The figure is exact to within one tick (and the few instructions of the
//! exception handler per wrap, about every 671 M instructions).

use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;

/// The MPS2 FPGA images' system clock, Hz (QEMU's `mps2` machines: `SYSCLK_FRQ`).
pub const SYSCLK_HZ: u64 = 25_000_000;
/// Instructions per SysTick tick under `-icount shift=0` (1 ns each).
pub const NS_PER_TICK: u64 = 1_000_000_000 / SYSCLK_HZ;
const RELOAD: u32 = 0x00FF_FFFF;

static WRAPS: AtomicU32 = AtomicU32::new(0);

/// Starts SysTick from the processor clock, counting down from its largest reload value.
pub fn start(syst: &mut SYST) {
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(RELOAD);
    syst.clear_current();
    WRAPS.store(0, Ordering::SeqCst);
    syst.enable_interrupt();
    syst.enable_counter();
    // The cleared counter reads 0 until its first tick loads the reload value.
    while SYST::get_current() == 0 {}
}

/// Ticks since [`start`].
pub fn ticks() -> u64 {
    loop {
        let w = WRAPS.load(Ordering::SeqCst);
        let cur = SYST::get_current();
        if WRAPS.load(Ordering::SeqCst) == w {
            return u64::from(w) * (u64::from(RELOAD) + 1) + u64::from(RELOAD - cur);
        }
    }
}

/// Instructions since [`start`] (under `-icount shift=0`).
pub fn instructions() -> u64 {
    ticks() * NS_PER_TICK
}

/// Microseconds since [`start`] (of virtual time: real time without `-icount`).
pub fn micros() -> u64 {
    ticks() / (SYSCLK_HZ / 1_000_000)
}

/// Counts a wrap (call from the SysTick exception).
pub fn on_systick() {
    WRAPS.fetch_add(1, Ordering::SeqCst);
}
