//! khepera-sim: a simulated Khepera III that behaves, on the wire, like the real robot running
//! its stock firmware (the serial text protocol of `khepera-protocol`).
//!
//! The crate is built as firmware would be:
//! - [`firmware::Firmware`] is the main loop: bytes in, bytes out, and an injected clock
//!   (`poll(now, input, output, probe)`), with no I/O and no allocation;
//! - [`model`] is the differential-drive model (wheel controllers, encoders, pose);
//! - [`sensors`] computes IR readings by ray casting on the [`map::World`];
//! - [`faults`] injects seeded, deterministic link and robot faults;
//! - with the `std` feature (default), [`serve`] runs the loop over any `Read + Write` port in
//!   real time times a speed-up, and the `khepera-sim` binary opens a pty or a serial device.
//!
//! Without the `std` feature the crate is `no_std`.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod faults;
pub mod firmware;
pub mod map;
pub mod model;
pub mod onboard;
pub mod sensors;
#[cfg(feature = "std")]
pub mod serve;

pub use faults::FaultConfig;
pub use firmware::{Firmware, FirmwareConfig, Micros, PollResult, Probe};
pub use map::World;
pub use model::{DriveParams, Pose};
#[cfg(feature = "std")]
pub use serve::{serve, Collision, SimConfig, SimError, SimReport, TracePoint};
