//! UART0 of the MPS2 boards: an Arm CMSDK APB UART at 0x4000_4000 (QEMU's `cmsdk-apb-uart`,
//! the first `-serial` of `mps2-an385` / `mps2-an386`). One byte of buffer each way; QEMU holds
//! further input back until it is read, so nothing is lost.

use core::ptr::{read_volatile, write_volatile};

const BASE: usize = 0x4000_4000;
const DATA: usize = BASE;
const STATE: usize = BASE + 0x04;
const CTRL: usize = BASE + 0x08;
const BAUDDIV: usize = BASE + 0x10;

const STATE_TX_FULL: u32 = 1 << 0;
const STATE_RX_FULL: u32 = 1 << 1;
const CTRL_TX_EN: u32 = 1 << 0;
const CTRL_RX_EN: u32 = 1 << 1;
/// Smallest divider the UART accepts (QEMU ignores the transmitter below it); the link speed
/// means nothing on a pseudo-terminal.
const MIN_BAUDDIV: u32 = 16;

/// The UART, enabled both ways.
#[derive(Debug)]
pub struct Uart(());

impl Uart {
    /// Enables the transmitter and the receiver.
    pub fn init() -> Uart {
        // SAFETY: the UART's registers, this program's only user of them.
        unsafe {
            write_volatile(CTRL as *mut u32, 0);
            write_volatile(BAUDDIV as *mut u32, MIN_BAUDDIV);
            write_volatile(CTRL as *mut u32, CTRL_TX_EN | CTRL_RX_EN);
        }
        Uart(())
    }

    /// A received byte, if one is waiting.
    pub fn read(&mut self) -> Option<u8> {
        // SAFETY: as above.
        unsafe {
            (read_volatile(STATE as *const u32) & STATE_RX_FULL != 0)
                .then(|| read_volatile(DATA as *const u32) as u8)
        }
    }

    /// Sends `b`, waiting while the transmitter is full.
    pub fn write(&mut self, b: u8) {
        // SAFETY: as above.
        unsafe {
            while read_volatile(STATE as *const u32) & STATE_TX_FULL != 0 {}
            write_volatile(DATA as *mut u32, u32::from(b));
        }
    }
}
