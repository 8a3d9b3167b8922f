//! The robot's firmware on the Cortex-M4F, served on UART0: the simulated Khepera III's main
//! loop (`khepera_sim::Firmware`, built without std) with the `Q` extension's on-board memory
//! in statics, so a host talks to it over QEMU's `-serial pty` exactly as to `khepera-sim`:
//! the text command set, map and mission transfers, on-board planning (`khepera-onboard`,
//! `isoc-core`) and the plan read-back. QEMU has no wheels: the simulator's drive model stands
//! in for the motors (an open floor, no obstacles), clocked by SysTick (real time without
//! `-icount`).
#![no_std]
#![no_main]

use core::ptr::addr_of_mut;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use isoc_core::geometry::Point;
use isoc_core::plan::{LegKind, Waypoint};
use isoc_mcu::clock;
use isoc_mcu::uart::Uart;
use khepera_protocol::frame::{WireMove, MAX_Q_FRAME_REPLY};
use khepera_sim::onboard::planner::{PlannerMemory, LAYOUT, MAP_WORDS};
use khepera_sim::onboard::{OnBoardMemory, MAX_MAP_BYTES, MAX_MOVES};
use khepera_sim::{Firmware, FirmwareConfig, Pose};

const NO_MOVE: WireMove = WireMove { left: 0, right: 0 };
const NO_WAYPOINT: Waypoint = Waypoint { p: Point::new(0.0, 0.0), leg: LegKind::Main };

static mut MAP_BITS: [u8; MAX_MAP_BYTES] = [0; MAX_MAP_BYTES];
static mut MISSION_MOVES: [WireMove; MAX_MOVES] = [NO_MOVE; MAX_MOVES];
static mut PLAN_MOVES: [WireMove; MAX_MOVES] = [NO_MOVE; MAX_MOVES];
static mut PLANE: [u64; MAP_WORDS] = [0; MAP_WORDS];
static mut ARENA: [u64; LAYOUT.arena_words()] = [0; LAYOUT.arena_words()];
static mut WAYPOINTS: [Waypoint; LAYOUT.max_waypoints] = [NO_WAYPOINT; LAYOUT.max_waypoints];
static mut WAYPOINTS_MM: [(f64, f64); LAYOUT.max_waypoints] = [(0.0, 0.0); LAYOUT.max_waypoints];

/// Request bytes taken from the UART but not yet by the firmware.
const PENDING: usize = 64;

#[entry]
fn main() -> ! {
    let mut cp = cortex_m::Peripherals::take().expect("core peripherals");
    clock::start(&mut cp.SYST);
    let mut uart = Uart::init();
    // SAFETY: the only references to the statics, taken once, single-threaded.
    let memory = unsafe {
        OnBoardMemory {
            map_bits: &mut *addr_of_mut!(MAP_BITS),
            mission_moves: &mut *addr_of_mut!(MISSION_MOVES),
            plan_moves: &mut *addr_of_mut!(PLAN_MOVES),
            planner: Some(PlannerMemory {
                map_words: &mut *addr_of_mut!(PLANE),
                arena: &mut *addr_of_mut!(ARENA),
                waypoints: &mut *addr_of_mut!(WAYPOINTS),
                waypoints_mm: &mut *addr_of_mut!(WAYPOINTS_MM),
            }),
        }
    };
    let Ok(mut fw) =
        Firmware::with_onboard(FirmwareConfig::default(), None, Pose::default(), memory)
    else {
        hprintln!("serve: the firmware refused its start pose");
        debug::exit(debug::EXIT_FAILURE);
        loop {}
    };
    hprintln!("serve: UART0 ready");
    let mut pending = [0u8; PENDING];
    let mut n = 0;
    let mut out = [0u8; MAX_Q_FRAME_REPLY];
    loop {
        while n < PENDING {
            match uart.read() {
                Some(b) => {
                    pending[n] = b;
                    n += 1;
                }
                None => break,
            }
        }
        let r = fw.poll(clock::micros(), &pending[..n], &mut out, &mut ());
        pending.copy_within(r.consumed..n, 0);
        n -= r.consumed;
        for &b in &out[..r.written] {
            uart.write(b);
        }
    }
}

isoc_mcu::runtime_handlers!();
